"""``docvo eval-depth``: depth AbsRel of a trained Depth-CNN on sequence directories, as JSON
(:func:`docvo.vo.depth_accuracy.sequence_depth_metrics`)."""

from __future__ import annotations

import argparse
import json

HELP = "depth AbsRel of a trained Depth-CNN on sequences"
DESCRIPTION = ("Depth AbsRel (metric and median-scaled) of the Depth-CNN in a networks checkpoint over every frame "
               "with ground-truth depth, at each sequence's native resolution; one JSON object per directory.")


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--checkpoint", required=True, help="networks checkpoint (docvo train's networks.pt)")
    p.add_argument("--data", nargs="+", required=True, help="sequence directories with ground-truth depth")


def run(args: argparse.Namespace) -> int:
    from docvo.data.layouts import open_sequence
    from docvo.networks.checkpoint import load_networks
    from docvo.vo.depth_accuracy import sequence_depth_metrics

    depth_net, _ = load_networks(args.checkpoint)
    report = {str(d): sequence_depth_metrics(depth_net, open_sequence(d)) for d in args.data}
    print(json.dumps(report, indent=1))
    return 0
