"""``docvo demo``: render (or reuse) the street, compare none / DOC / DOC+ on it, then the network rows.

The table is the paper's Table II's shape (:mod:`docvo.vo.experiment`); the network rows
(:mod:`docvo.vo.network_rows`) run when the shipped checkpoint exists.  Where sim cannot render, the
demo runs on the analytic corridor (:mod:`docvo.synthetic.corridor`) instead.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from docvo.cli import render
from docvo.cli.options import (
    add_correction_options, add_output_options, add_render_options, add_source_options, experiment_settings, print_result,
    set_threads, source_inputs,
)
from docvo.data.run_directory import check_apart, sub_run
from docvo.networks.config import SHIPPED_CHECKPOINT
from docvo.vo.default_rows import METHODS

HELP = "render the street and compare none / DOC / DOC+"
DESCRIPTION = ("Render (or reuse) the default street sequence, run the noisy-initialisation baseline, "
               "DOC and DOC+ with ground-truth depth, print a table like the paper's Table II.")

DEMO_FRAMES = 150


def configure(p: argparse.ArgumentParser) -> None:
    add_render_options(p, frames=DEMO_FRAMES)
    p.add_argument("--data", default="data/demo", help="where the rendered sequence is cached")
    p.add_argument("--network-checkpoint", default=SHIPPED_CHECKPOINT,
                   help="networks for the network rows (Pose-CNN alone, DOC/DOC+ from its poses); skipped when missing")
    p.add_argument("--no-networks", action="store_true", help="skip the network rows")
    add_source_options(p)
    add_correction_options(p)
    add_output_options(p, "out/demo")


def demo_sequence(args: argparse.Namespace) -> Any:
    """The cached street sequence in ``args.data`` (rendered when missing or made with other settings);
    the analytic corridor when sim cannot render the street."""
    from docvo.data.layouts import open_sequence

    data = Path(args.data)
    wanted = {"scene": args.scene, "frames": args.frames, "size": list(args.size), "seed": args.seed}
    if (data / "meta.json").is_file():
        try:
            seq = open_sequence(data)
            if {k: seq.meta.get(k) for k in wanted} == wanted:
                print(f"reusing the rendered sequence in {data}/ (same scene, frames, size and seed)")
                return seq
        except ValueError:  # a damaged cache is rendered again
            pass
    print(f"rendering {args.frames} frames of {args.scene!r} at {args.size[0]}x{args.size[1]} into {data}/ ...")
    try:
        render.render_sequence(args, data, progress=not args.no_progress)
    except (ImportError, NotImplementedError, RuntimeError) as e:
        return analytic_fallback(args, f"cannot render {args.scene!r} ({type(e).__name__}: {e})")
    return open_sequence(data)


def analytic_fallback(args: argparse.Namespace, why: str) -> Any:
    """The analytic corridor at the demo's frames, size and seed, saying why on stderr."""
    from docvo.synthetic.corridor import corridor_sequence

    print(f"docvo demo: {why}; running on the analytic ray-cast corridor instead", file=sys.stderr)
    return corridor_sequence(args.frames, tuple(args.size), args.seed)


def run(args: argparse.Namespace) -> int:
    from docvo.vo.experiment import run_experiment

    started = time.perf_counter()
    set_threads(args.threads)
    networks = None if args.no_networks else args.network_checkpoint
    check_apart(args.out, [("--data", args.data), ("--network-checkpoint", networks), *source_inputs(args).items()])
    settings = experiment_settings(args, METHODS)
    if args.frames < 3:  # checked before rendering: DOC+ needs three frames
        raise ValueError(f"--frames must be >= 3 for the demo (DOC+ uses three frames), got {args.frames}")
    seq = demo_sequence(args)
    print(f"running {', '.join(METHODS)} with ground-truth depth and noisy initial poses "
          f"(scale bias {args.pose_scale_bias:+.0%}, {args.pose_rotation_deg} deg, {args.pose_translation_m} m per frame)")
    print_result(run_experiment(seq, settings, args.out), started)
    if args.no_networks:
        return 0
    checkpoint = Path(args.network_checkpoint)
    if not checkpoint.is_file():
        print(f"\nno networks checkpoint at {checkpoint}: network rows skipped "
              f"(`make checkpoint` trains one; see README, Networks)")
        return 0
    from docvo.vo.network_rows import run_network_rows

    started = time.perf_counter()
    print(f"\nrunning the Pose-CNN alone, then DOC and DOC+ from its poses on Depth-CNN and exact depth ({checkpoint})")
    # the rows are a run of their own in OUT/networks, which the demo's next run replaces (docvo.data.run_directory)
    with sub_run(args.out, "networks", "network-rows") as target:
        rows = run_network_rows(seq, settings, checkpoint, target)
    print()
    print(rows.table())
    print(f"\noutputs in {Path(args.out) / 'networks'}/ (wall time {time.perf_counter() - started:.0f} s)")
    return 0
