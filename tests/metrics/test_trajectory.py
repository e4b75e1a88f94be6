"""Agreement of docvo.metrics.trajectory with evo (APE with SE(3)/Sim(3) alignment, frame-to-frame RPE), with a
literal port of the KITTI devkit's ``calcSequenceErrors``, and with hand-computed drift cases."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from evo.core import metrics as evo_metrics
from evo.core.trajectory import PosePath3D
from scipy.spatial.transform import Rotation

from docvo.metrics.report import format_evaluation
from docvo.testing.poses import random_rigid, random_walk
from docvo.metrics.trajectory import (KITTI_SEGMENT_LENGTHS, default_segment_lengths, evaluate, frame_to_frame_errors,
                                      kitti_segments, position_errors)

SEEDS = range(8)
TOL = 1e-6


def gt_and_estimate(seed: int, n: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """A ground truth and a drifting estimate in an unrelated world frame (random rigid offset, scale 0.7)."""
    rng = np.random.default_rng(seed)
    gt = random_walk(rng, n, 0.2)
    noisy = [np.eye(4)]
    for i in range(n - 1):
        step = np.linalg.inv(gt[i]) @ gt[i + 1]
        noise = np.eye(4)
        noise[:3, :3] = Rotation.from_rotvec(rng.normal(scale=0.01, size=3)).as_matrix()
        noise[:3, 3] = rng.normal(scale=0.05, size=3)
        noisy.append(noisy[-1] @ step @ noise)
    est = random_rigid(rng) @ np.stack(noisy)
    est[:, :3, 3] *= 0.7
    return gt, est


def evo_path(poses: np.ndarray) -> PosePath3D:
    return PosePath3D(poses_se3=list(poses))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("method", ["se3", "sim3"])
def test_ape_matches_evo(seed: int, method: str) -> None:
    gt, est = gt_and_estimate(seed)
    ref, traj = evo_path(gt), evo_path(est)
    r_evo, t_evo, s_evo = traj.align(ref, correct_scale=method == "sim3")
    ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    ape.process_data((ref, traj))

    errors, fit = position_errors(gt, est, method)
    assert np.abs(fit.rotation - r_evo).max() < TOL
    assert np.abs(fit.translation - t_evo).max() < TOL
    assert abs(fit.scale - s_evo) < TOL
    assert np.abs(errors - ape.error).max() < TOL
    result = evaluate(gt, est, segment_lengths=[10.0, 20.0], alignment=method)
    evo_stats = ape.get_all_statistics()
    for name in ("rmse", "mean", "median", "std", "min", "max", "sse"):
        assert abs(getattr(result.ate, name) - evo_stats[name]) < TOL, name
    assert np.abs(fit.apply(est) - np.stack(traj.poses_se3)).max() < TOL


@pytest.mark.parametrize("seed", SEEDS)
def test_ape_without_alignment_matches_evo(seed: int) -> None:
    gt, est = gt_and_estimate(seed)
    ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    ape.process_data((evo_path(gt), evo_path(est)))
    assert np.abs(position_errors(gt, est, "none")[0] - ape.error).max() < TOL


@pytest.mark.parametrize("seed", SEEDS)
def test_frame_to_frame_rpe_matches_evo(seed: int) -> None:
    gt, est = gt_and_estimate(seed)
    ours_t, ours_r = frame_to_frame_errors(gt, est)
    result = evaluate(gt, est, segment_lengths=[10.0])
    for relation, ours, stats in (
        (evo_metrics.PoseRelation.translation_part, ours_t, result.rpe_trans),
        (evo_metrics.PoseRelation.rotation_angle_deg, ours_r, result.rpe_rot),
    ):
        rpe = evo_metrics.RPE(relation, delta=1, delta_unit=evo_metrics.Unit.frames, all_pairs=False)
        rpe.process_data((evo_path(gt), evo_path(est)))
        assert np.abs(ours - rpe.error).max() < TOL
        assert abs(stats.rmse - rpe.get_statistic(evo_metrics.StatisticsType.rmse)) < TOL


def devkit_errors(poses_gt: np.ndarray, poses_result: np.ndarray, lengths: list[float]) -> tuple[float, float]:
    """Literal port of evaluate_odometry.cpp (calcSequenceErrors + pooled mean), in float64."""
    dist = [0.0]
    for i in range(1, len(poses_gt)):
        dist.append(dist[i - 1] + float(np.linalg.norm(poses_gt[i - 1][:3, 3] - poses_gt[i][:3, 3])))
    errs = []
    for first_frame in range(0, len(poses_gt), 10):
        for length in lengths:
            last_frame = next((i for i in range(first_frame, len(dist)) if dist[i] > dist[first_frame] + length), -1)
            if last_frame == -1:
                continue
            delta_gt = np.linalg.inv(poses_gt[first_frame]) @ poses_gt[last_frame]
            delta_result = np.linalg.inv(poses_result[first_frame]) @ poses_result[last_frame]
            pose_error = np.linalg.inv(delta_result) @ delta_gt
            d = 0.5 * (pose_error[0, 0] + pose_error[1, 1] + pose_error[2, 2] - 1.0)
            r_err = math.acos(max(min(d, 1.0), -1.0))
            t_err = float(np.linalg.norm(pose_error[:3, 3]))
            errs.append((r_err / length, t_err / length))
    return sum(e[1] for e in errs) / len(errs), sum(e[0] for e in errs) / len(errs)


@pytest.mark.parametrize("seed", SEEDS)
def test_kitti_errors_match_devkit_port(seed: int) -> None:
    gt, est = gt_and_estimate(seed, n=120)
    lengths = [5.0, 10.0, 25.0, 50.0, 100.0]
    t_ref, r_ref = devkit_errors(gt, est, lengths)
    seg = kitti_segments(gt, est, lengths)
    assert abs(seg.rte_percent - 100.0 * t_ref) < TOL
    assert abs(seg.rre_deg_per_100m - 100.0 * math.degrees(r_ref)) < TOL


def straight_line(n: int) -> np.ndarray:
    """``n`` poses 1 m apart along the camera's z axis (forward), no rotation."""
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, 2, 3] = np.arange(n, dtype=np.float64)
    return poses


def test_scale_drift_gives_hand_computed_rte() -> None:
    # 41 poses, 1 m apart: 40 m of path. The estimate moves 1.1 m per frame.
    # A segment of length L ends at the first frame with dist > dist[f] + L, i.e. at f + L + 1,
    # so |E_t| = 0.1 (L + 1) and t_err = 0.1 (L + 1) / L.
    # L = 10: starts 0, 10, 20 (need f + 11 <= 40), t_err = 0.11 each.
    # L = 20: starts 0, 10 (need f + 21 <= 40), t_err = 0.105 each.
    # Pooled mean: (3 * 0.11 + 2 * 0.105) / 5 = 0.108 -> RTE 10.8 %.
    gt = straight_line(41)
    est = gt.copy()
    est[:, :3, 3] *= 1.1
    result = evaluate(gt, est, segment_lengths=[10.0, 20.0], alignment="sim3")
    assert result.segments_per_length == (3, 2)
    assert result.rte_percent == pytest.approx(10.8, abs=1e-9)
    assert result.rre_deg_per_100m == pytest.approx(0.0, abs=1e-9)
    assert result.rpe_trans.rmse == pytest.approx(0.1, abs=1e-12)
    # The ground truth is collinear (evo's Umeyama refuses it); Sim(3) still removes the scale exactly.
    assert result.ate.rmse == pytest.approx(0.0, abs=1e-9)
    assert result.alignment_scale == pytest.approx(1 / 1.1, abs=1e-12)


def test_constant_yaw_bias_gives_hand_computed_rre() -> None:
    # Every estimated step turns by delta about the camera's y axis, then moves 1 m forward;
    # the ground truth goes straight. A segment of length L spans L + 1 steps (see above), so
    # E_R has angle delta (L + 1) and r_err = delta (L + 1) / L:
    # pooled over 3 segments of L = 10 and 2 of L = 20: (3 * 1.1 + 2 * 1.05) / 5 * delta = 1.08 delta.
    delta = 1e-3
    n = 41
    step = np.eye(4)
    step[:3, :3] = Rotation.from_rotvec([0.0, delta, 0.0]).as_matrix()
    step[2, 3] = 1.0
    est = [np.eye(4)]
    for _ in range(n - 1):
        est.append(est[-1] @ step)
    result = evaluate(straight_line(n), np.stack(est), segment_lengths=[10.0, 20.0], alignment="se3")
    assert result.rre_deg_per_100m == pytest.approx(1.08 * delta * 180.0 / math.pi * 100.0, rel=1e-9)
    # Each step's relative pose differs from the truth by the rotation alone.
    assert result.rpe_rot.rmse == pytest.approx(math.degrees(delta), rel=1e-9)
    assert result.rpe_trans.rmse == pytest.approx(0.0, abs=1e-12)


def test_a_path_no_segment_fits_still_gets_ate_and_rpe() -> None:
    """As evo does: ATE and RPE are reported; RTE/RRE are NaN (None in JSON) with the reason, and
    the report says why they are absent instead of failing."""
    gt, est = gt_and_estimate(0)
    r = evaluate(gt, est, [5000.0])
    assert np.isnan(r.rte_percent) and np.isnan(r.rre_deg_per_100m) and not r.has_kitti
    assert "no KITTI segment fits" in r.kitti_note and r.ate.rmse > 0 and r.rpe_trans.rmse > 0
    d = r.to_dict()
    assert d["rte_percent"] is None and d["rre_deg_per_100m"] is None
    json.dumps(d, allow_nan=False)
    report = format_evaluation(r, "gt.txt", "est.txt")
    assert "RTE and RRE not computed: no KITTI segment fits" in report and "ATE rmse" in report
    assert "\n       RTE\t" not in report


def test_identical_kitti_files_score_zero(tmp_path) -> None:
    """Two identical files at a KITTI file's printed precision (rotations orthonormal only to ~1e-7)
    score RRE 0 and RTE ~0: the inverses are general matrix inverses, as the devkit's."""
    gt, _ = gt_and_estimate(0)
    rounded = np.array([[float(f"{v:.6e}") for v in row] for row in gt.reshape(-1, 16)]).reshape(-1, 4, 4)
    R = rounded[:, :3, :3]
    assert np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max() > 1e-9   # not orthonormal to float64
    r = evaluate(rounded, rounded, [10.0, 25.0])
    assert r.rre_deg_per_100m == 0.0 and r.rte_percent < 1e-9 and r.rpe_rot.rmse < 1e-6


def test_default_segment_lengths():
    """The devkit's 100..800 m for every path of 350 m or more (KITTI 10's 920 m included); KITTI's
    lengths scaled to the path below that: 150 m gets 10..80 m, 349 m gets 25..200 m."""
    poses = np.tile(np.eye(4), (151, 1, 1))
    for length, expected in ((150.0, tuple(10.0 * k for k in range(1, 9))), (349.0, tuple(25.0 * k for k in range(1, 9))),
                             (350.0, KITTI_SEGMENT_LENGTHS), (920.0, KITTI_SEGMENT_LENGTHS), (1500.0, KITTI_SEGMENT_LENGTHS)):
        poses[:, 2, 3] = np.linspace(0.0, length, 151)
        assert default_segment_lengths(poses) == expected, length
