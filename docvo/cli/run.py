"""``docvo run``: the VO pipeline (none / DOC / DOC+) over one sequence (:mod:`docvo.vo.experiment`)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from docvo.cli.options import (add_correction_options, add_output_options, add_source_options, experiment_settings,
                               non_negative_int, positive_int, print_result, set_threads, source_inputs)
from docvo.data.run_directory import check_apart
from docvo.vo.default_rows import METHODS

HELP = "run none / DOC / DOC+ over a sequence"
DESCRIPTION = "Run the VO pipeline over a sequence and write trajectories, metrics.json, plots and maps."

#: The ``data`` argument naming the renderer-free corridor (:func:`docvo.synthetic.corridor.corridor_sequence`).
ANALYTIC = "analytic"
ANALYTIC_FRAMES = 100
ANALYTIC_SIZE = (416, 128)
#: Bytes a frame of the analytic corridor certainly costs: its ground-truth and initial poses, each
#: a 4x4 float64 matrix (docvo.memory's lower-bound rule).
ANALYTIC_BYTES_PER_FRAME = 2 * 16 * 8


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", help="sequence directory (docvo render output, or a KITTI odometry, TUM RGB-D or EuRoC MAV sequence), "
                                f"or '{ANALYTIC}' (the ray-cast corridor of docvo.synthetic.corridor, no renderer: --frames or "
                                f"{ANALYTIC_FRAMES} frames at --working-size or {ANALYTIC_SIZE[0]}x{ANALYTIC_SIZE[1]})")
    p.add_argument("--method", nargs="+", default=list(METHODS), metavar="METHOD",
                   help=f"methods to run, in order: {', '.join(METHODS)} or a method's import path package.module:Name or "
                        "path/to/file.py:Name (docvo.correction.method_interface)")
    p.add_argument("--frames", type=positive_int, default=None, help="use the first N frames (None = all)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the noise models")
    add_source_options(p)
    add_correction_options(p)
    add_output_options(p, "out/run")


def load(data: str, frames: int | None, size: tuple[int, int] | None, seed: int) -> Any:
    """The sequence directory ``data`` (any layout :func:`docvo.data.layouts.open_sequence` recognises),
    or the analytic corridor (``frames`` or 100 frames at ``size`` or 416x128)."""
    if data == ANALYTIC:
        from docvo.memory import check_memory
        from docvo.synthetic.corridor import corridor_sequence

        n = frames or ANALYTIC_FRAMES
        # refused before the trajectory is built: a 4x4 float64 pose a frame (--frames 1000000000 ran for minutes
        # filling 128 GB before failing or paging the machine)
        check_memory(f"frames={n}", n * ANALYTIC_BYTES_PER_FRAME)
        return corridor_sequence(n, size or ANALYTIC_SIZE, seed)
    if not Path(data).is_dir():
        raise FileNotFoundError(f"{data}: no such sequence directory (render one with `docvo render --out DIR`)")
    from docvo.data.layouts import open_sequence

    return open_sequence(data)


def run(args: argparse.Namespace) -> int:
    from docvo.vo.experiment import run_experiment

    started = time.perf_counter()
    set_threads(args.threads)
    check_apart(args.out, [("DATA", None if args.data == ANALYTIC else args.data), *source_inputs(args).items()])
    settings = experiment_settings(args, args.method)
    seq = load(args.data, args.frames, args.working_size, args.seed)
    if "summary" in seq.meta:  # the real-data loaders say what they kept
        print(seq.meta["summary"])
    print_result(run_experiment(seq, settings, args.out), started)
    return 0
