"""Command-line arguments of ``docvo train``, kept free of torch so that building the ``docvo``
parser stays fast."""

from __future__ import annotations

import argparse


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """Arguments of ``docvo train`` (adds them to ``parser`` if given, for a CLI sub-command)."""
    p = parser or argparse.ArgumentParser(prog="docvo train", description="Train the Depth-CNN and Pose-CNN.")
    p.add_argument("--data", nargs="+", required=True, help="training sequence directories (sim.io.load_sequence)")
    p.add_argument("--config", choices=["tiny", "default"], default="tiny", help="configuration preset")
    p.add_argument("--out", required=True, help="output directory (checkpoints, history, config)")
    p.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    p.add_argument("--val", nargs="+", help="held-out validation sequence directories")
    p.add_argument("--steps", type=int, help="override the preset's number of steps")
    p.add_argument("--seed", type=int, help="override the preset's seed")
    p.add_argument("--supervision", choices=["self", "supervised"], help="override the loss (default: self)")
    p.add_argument("--batch-size", type=int, help="override the preset's batch size")
    p.add_argument("--threads", type=int, help="torch CPU threads per process")
    p.add_argument("--device", choices=["cpu", "cuda", "auto"], default="cpu")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p
