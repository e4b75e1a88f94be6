"""Contracts of docvo.metrics.report.format_evaluation, the text ``docvo eval`` prints: evo's APE
block verbatim, the segment lengths always named (and whether they are the devkit's), a summary
row per metric with the result's own numbers, and the alignment named in the APE title. (A path
no segment fits: tests/metrics/test_trajectory.py.)"""

from __future__ import annotations

import numpy as np
from evo.core import metrics as evo_metrics
from evo.core.trajectory import PosePath3D
from scipy.spatial.transform import Rotation

from docvo.metrics.report import format_evaluation
from docvo.metrics.trajectory import KITTI_SEGMENT_LENGTHS, evaluate


def gt_and_estimate(n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A turning ground truth ~1 m a step and a drifting estimate of it at 0.7 of its scale, in
    another world frame."""
    rng = np.random.default_rng(0)
    gt, est = [np.eye(4)], [np.eye(4)]
    for _ in range(n - 1):
        step = np.eye(4)
        step[:3, :3] = Rotation.from_rotvec(rng.normal(scale=0.1, size=3)).as_matrix()
        step[:3, 3] = [0.0, 0.0, 1.0]
        noise = np.eye(4)
        noise[:3, :3] = Rotation.from_rotvec(rng.normal(scale=0.01, size=3)).as_matrix()
        noise[:3, 3] = rng.normal(scale=0.05, size=3)
        gt.append(gt[-1] @ step)
        est.append(est[-1] @ step @ noise)
    offset = np.eye(4)
    offset[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix()
    offset[:3, 3] = [5.0, -2.0, 1.0]
    est = offset @ np.stack(est)
    est[:, :3, 3] *= 0.7
    return np.stack(gt), est


def evo_path(poses: np.ndarray) -> PosePath3D:
    return PosePath3D(poses_se3=list(poses))


def test_report_prints_ape_like_evo_and_the_segment_lengths() -> None:
    """The Sim(3)-aligned APE block is evo's own ``pretty_str``; the lengths are named, the
    non-devkit ones flagged, and a length no segment fits said."""
    gt, est = gt_and_estimate()
    ref, traj = evo_path(gt), evo_path(est)
    traj.align(ref, correct_scale=True)
    ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    ape.process_data((ref, traj))
    evo_block = "APE w.r.t. translation part (m)\n(with Sim(3) Umeyama alignment)\n"
    report = format_evaluation(evaluate(gt, est, [10.0, 25.0, 1000.0], alignment="sim3"), "gt.txt", "est.txt")
    assert ape.get_result().pretty_str(title=False) in report
    assert evo_block in report
    assert "segment lengths 10, 25, 1000 (m; not the devkit's 100..800 m" in report
    assert "no segment for 1000 m" in report


def test_the_summary_rows_are_the_results_numbers_and_the_alignment_is_named() -> None:
    """Names and files open the report; the summary has RTE, RRE, ATE, RPE rows with 6 decimals of
    the result's own values; the APE title says "not aligned" without alignment."""
    gt, est = gt_and_estimate()
    r = evaluate(gt, est, [10.0, 20.0], alignment="none")
    report = format_evaluation(r, "gt.txt", "est.txt")
    assert report.startswith(f"est.txt against gt.txt: {len(gt)} poses\n")
    summary = report[report.index("Summary ("):]
    for name, value in (("RTE", r.rte_percent), ("RRE", r.rre_deg_per_100m), ("ATE rmse", r.ate.rmse),
                        ("RPE t rmse", r.rpe_trans.rmse), ("RPE R rmse", r.rpe_rot.rmse)):
        assert f"{name:>10}\t{value:.6f}\t" in summary, name
    assert "APE w.r.t. translation part (m)\n(not aligned)\n" in report and "ATE alignment none" in summary


def test_the_devkit_lengths_are_said_to_be_the_devkits() -> None:
    """With KITTI's 100..800 m the KITTI block says so (no comparability warning)."""
    gt, est = gt_and_estimate(n=5)
    gt[:, :3, 3] *= 300.0   # a path long enough for every devkit length
    est[:, :3, 3] *= 300.0
    report = format_evaluation(evaluate(gt, est, list(KITTI_SEGMENT_LENGTHS)))
    assert "(m; the KITTI devkit's lengths)" in report and "not comparable" not in report
