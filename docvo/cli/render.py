"""``docvo render``: render a sequence to a directory in the KITTI odometry layout (:mod:`sim.sequence`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from docvo.cli.options import CHANNELS, DEPTH_FORMATS, add_render_options, channel_list
from docvo.data.run_directory import owned_output

HELP = "render a sequence to a directory"
DESCRIPTION = "Render a sequence (images, depth, poses, masks, flow) in the KITTI odometry layout."


def configure(p: argparse.ArgumentParser) -> None:
    add_render_options(p)
    p.add_argument("--first", type=int, default=0,
                   help="first frame of a range: render frames FIRST..FIRST+FRAMES-1 of the scene's sequence")
    p.add_argument("--channels", type=channel_list, default=CHANNELS, metavar="LIST",
                   help=f"comma-separated channels to write (default: all: {','.join(CHANNELS)}; rgb always; "
                        f"flow is about half of a render's bytes)")
    p.add_argument("--depth-format", choices=DEPTH_FORMATS, default="npy",
                   help="depth files: npy (float32 metres) or png16 (KITTI's 16-bit PNG, 1/256 m, up to 256 m; "
                        "farther depth is written as 0, invalid, and counted; depth/units.json states the unit)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


#: The files of a render written before run manifests, named when such a folder is refused.
RENDER_SIGNATURE = ("meta.json", "poses.txt")


def render_sequence(args: argparse.Namespace, out: Path, progress: bool = True) -> Path:
    """Render the sequence that :func:`~docvo.cli.options.add_render_options`' options describe into ``out``."""
    from sim.sequence import check_render_arguments, render_to_directory

    options = dict(baseline=None if args.mono else args.baseline, shading=args.shading, fps=args.fps,
                   exposure_std=args.exposure_std, brightness_std=args.brightness_std, noise_std=args.noise_std)
    extra = {k: getattr(args, k) for k in ("first", "channels", "depth_format") if hasattr(args, k)}  # demo: the defaults
    if extra.get("first", 0) < 0:
        raise ValueError(f"--first must be a frame index >= 0, got {extra['first']}")
    arguments = dict(scene_params=dict(args.param) or None, **extra, **variant_options(args.scene, options))
    # refused before the output folder is touched: a bad parameter leaves no "failed" run behind
    check_render_arguments(args.scene, args.frames, args.size, **arguments)
    # the render owns ``out``: a re-render replaces an earlier one whole, once complete (docvo.data.run_directory)
    with owned_output(out, "render", RENDER_SIGNATURE) as target:
        render_to_directory(args.scene, args.frames, args.size, args.seed, target, gl_platform=args.gl_platform,
                            progress=progress, **arguments)
    return Path(out)


def variant_options(scene: str, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` without those a scene variant sets and the command line left at their defaults,
    so that ``--scene street-glossy`` renders with the variant's shading unless ``--shading`` says otherwise."""
    from sim.nuisance import Nuisance
    from sim.sequence import SequenceOptions
    from sim.variants import VARIANTS

    if scene not in VARIANTS:
        return options
    defaults = {**vars(SequenceOptions()), **vars(Nuisance())}
    return {k: v for k, v in options.items() if not (k in VARIANTS[scene].options and v == defaults.get(k))}


def run(args: argparse.Namespace) -> int:
    out = render_sequence(args, Path(args.out), progress=not args.no_progress)
    span = f"frames {args.first}..{args.first + args.frames - 1}" if args.first else f"{args.frames} frames"
    print(f"rendered {span} of {args.scene!r} into {out} ({', '.join(args.channels)}; depth as {args.depth_format})")
    beyond = json.loads((out / "meta.json").read_text()).get("depth_beyond_range", {})
    if beyond.get("pixels"):  # written as 0 (invalid), never clipped to a wrong depth: say how many
        print(f"docvo render: warning: {beyond['pixels']} depth pixels in {beyond['frames']} frame(s) lie beyond png16's "
              f"{beyond['max_m']:.3f} m and were written as 0 (invalid; counted in {out / 'meta.json'}); "
              f"--depth-format npy keeps them", file=sys.stderr)
    return 0
