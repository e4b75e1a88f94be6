"""``docvo train``: train the Depth-CNN and Pose-CNN on sequence directories (:mod:`docvo.training.trainer`).

A preset of :mod:`docvo.training.config` with the overrides given, trained on the directories of
``--data`` (any layout :func:`docvo.data.layouts.open_sequence` recognises) and validated on ``--val``.
For data parallelism run it under ``torchrun``: ``torchrun --nproc_per_node=N -m docvo.cli train ...``.
"""

from __future__ import annotations

import argparse

from docvo.cli.options import non_negative_int, positive_int
from docvo.training.config import DEVICES, PRESETS, SUPERVISIONS

HELP = "train the Depth-CNN and Pose-CNN on rendered sequences"
DESCRIPTION = "Self-supervised (stereo + temporal) or supervised training of the networks."


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", nargs="+", required=True, help="training sequence directories")
    p.add_argument("--config", choices=tuple(PRESETS), default="tiny", help="configuration preset")
    p.add_argument("--out", required=True, help="output directory (checkpoints, history, config)")
    p.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    p.add_argument("--val", nargs="+", help="held-out validation sequence directories")
    p.add_argument("--steps", type=int, help="override the preset's number of steps")
    p.add_argument("--seed", type=non_negative_int, help="override the preset's seed")
    p.add_argument("--supervision", choices=SUPERVISIONS, help="override the loss (default: self)")
    p.add_argument("--batch-size", type=positive_int, help="override the preset's batch size")
    p.add_argument("--threads", type=int, help="threads per process for torch, numba and BLAS together "
                   "(default: the preset's)")
    p.add_argument("--device", choices=DEVICES, default="cpu",
                   help="cpu; cuda (one GPU per process, cuda:LOCAL_RANK under torchrun; refused where torch sees "
                        "none); auto (cuda where available, else cpu)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from docvo.data.layouts import open_sequence
    from docvo.data.run_directory import check_apart
    from docvo.training.config import preset
    from docvo.training.trainer import train

    overrides = {"steps": args.steps, "seed": args.seed, "supervision": args.supervision, "batch_size": args.batch_size,
                 "num_threads": args.threads}
    config = replace(preset(args.config), **{k: v for k, v in overrides.items() if v is not None})
    metadata = {"preset": args.config, "data": [str(p) for p in args.data], "val": [str(p) for p in (args.val or [])]}
    check_apart(args.out, [*(("--data", p) for p in args.data), *(("--val", p) for p in args.val or ())])
    sequences = [open_sequence(p) for p in args.data]
    val = [open_sequence(p) for p in args.val] if args.val else None
    result = train(config, sequences, args.out, val_sequences=val, resume=args.resume, progress=not args.no_progress,
                   device=args.device, metadata=metadata)
    if result.is_main:   # under torchrun only rank 0 reports (it wrote the files)
        print(trained_summary(result))
    return 0


def trained_summary(result) -> str:
    """What a finished training wrote and where it ended: step, last losses, the files."""
    from docvo.training.trainer import CHECKPOINT, CONFIG, HISTORY, NETWORKS

    last = result.history[-1] if result.history else {}
    val = result.val_history[-1] if result.val_history else {}
    loss = last.get("total_mean_over_ranks", last.get("total"))
    losses = f"training loss {loss:.4f}" if loss is not None else "no training loss logged"
    if "val_total" in val:  # evaluate()'s terms are val_*, beside the step
        losses += f", validation loss {val['val_total']:.4f}"
    files = ", ".join(str(result.out_dir / f) for f in (NETWORKS, CHECKPOINT, HISTORY, CONFIG))
    return (f"trained to step {result.step} ({losses})\nwrote {files}\n"
            f"use it with: docvo run DIR --depth network --init network --checkpoint {result.out_dir / NETWORKS}")
