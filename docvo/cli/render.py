"""``docvo render``: render a sequence to a directory in the KITTI odometry layout (:mod:`sim.sequence`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from docvo.cli.options import add_render_options

HELP = "render a sequence to a directory"
DESCRIPTION = "Render a sequence (images, depth, poses, masks, flow) in the KITTI odometry layout."


def configure(p: argparse.ArgumentParser) -> None:
    add_render_options(p)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def render_sequence(args: argparse.Namespace, out: Path, progress: bool = True) -> Path:
    """Render the sequence that :func:`~docvo.cli.options.add_render_options`' options describe into ``out``."""
    from sim.sequence import render_to_directory

    if not args.mono and not 0 < args.baseline < float("inf"):  # checked before the progress bar starts
        raise ValueError(f"--baseline must be a positive number of metres (or use --mono), got {args.baseline}")
    return render_to_directory(
        args.scene, args.frames, args.size, args.seed, out, scene_params=dict(args.param) or None,
        baseline=None if args.mono else args.baseline, shading=args.shading, fps=args.fps,
        exposure_std=args.exposure_std, brightness_std=args.brightness_std, noise_std=args.noise_std,
        gl_platform=args.gl_platform, progress=progress,
    )


def run(args: argparse.Namespace) -> int:
    out = render_sequence(args, Path(args.out), progress=not args.no_progress)
    print(f"rendered {args.frames} frames of {args.scene!r} into {out}")
    return 0
