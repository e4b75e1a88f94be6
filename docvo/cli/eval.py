"""``docvo eval``: RTE/RRE, ATE and RPE of one trajectory file against another (:mod:`docvo.metrics`).

Starts without torch, sim or matplotlib: it reads two text files and prints numbers.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from docvo.cli.options import add_lengths_and_align
from docvo.metrics.association import DEFAULT_MAX_DIFF_S

HELP = "evaluate a trajectory file against ground truth"
DESCRIPTION = "Print RTE/RRE (KITTI devkit), ATE and RPE of EST against GT, laid out like evo."


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("gt", metavar="GT", help="ground-truth trajectory (KITTI or TUM format)")
    p.add_argument("est", metavar="EST", help="estimated trajectory (KITTI or TUM format); two TUM files are paired by "
                                              "nearest timestamp as evo does, otherwise line by line")
    add_lengths_and_align(p)
    p.add_argument("--t-max-diff", type=float, default=DEFAULT_MAX_DIFF_S, help="TUM files: largest time difference of a pair (s)")
    p.add_argument("--t-offset", type=float, default=0.0, help="TUM files: seconds added to EST's timestamps")


def run(args: argparse.Namespace) -> int:
    from docvo.data.trajectory_files import read_trajectory_stamped
    from docvo.metrics.association import associate_timestamps
    from docvo.metrics.report import format_evaluation
    from docvo.metrics.trajectory import default_segment_lengths, evaluate

    for path in (args.gt, args.est):
        if not Path(path).is_file():
            raise FileNotFoundError(f"{path}: no such trajectory file")
    (t_gt, gt), (t_est, est) = read_trajectory_stamped(args.gt), read_trajectory_stamped(args.est)
    if t_gt is not None and t_est is not None:
        i_gt, i_est = associate_timestamps(t_gt, t_est, args.t_max_diff, args.t_offset)
        print(f"associated {i_gt.size} of at most {min(gt.shape[0], est.shape[0])} poses by timestamp "
              f"(max diff {args.t_max_diff:g} s, estimate offset {args.t_offset:g} s)")
        gt, est = gt[i_gt], est[i_est]
    elif gt.shape[0] != est.shape[0]:
        raise ValueError(f"{args.gt} has {gt.shape[0]} poses but {args.est} has {est.shape[0]}; without timestamps in "
                         "both (TUM files) poses are paired line by line, so the counts must match")
    lengths = tuple(args.lengths) if args.lengths else default_segment_lengths(gt)
    print(format_evaluation(evaluate(gt, est, lengths, args.align), reference=args.gt, estimate=args.est))
    return 0
