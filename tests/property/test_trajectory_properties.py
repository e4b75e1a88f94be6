"""Properties of docvo.metrics.trajectory and docvo.metrics.alignment on random trajectories, and their degenerate inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from docvo.metrics.alignment import align_trajectory, umeyama
from docvo.testing.poses import random_rigid
from docvo.metrics.trajectory import ate_rmse, evaluate, frame_to_frame_errors, kitti_segments

# A quarter of the active profile's examples (25 under the default profile): the suite has a time
# budget, and a deeper profile registered in tests/conftest.py still scales these up.
EXAMPLES = max(10, settings().max_examples // 4)
LENGTHS = (5.0, 10.0, 20.0)


@st.composite
def trajectory_pairs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    """A ground truth ``T_w_c`` (30..80 poses, ~1 m steps, random turns) and a noisy estimate of it."""
    n = draw(st.integers(30, 80))
    turn = draw(st.floats(0.0, 0.3))
    noise = draw(st.floats(0.0, 0.1))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    gt, est = [np.eye(4)], [np.eye(4)]
    for _ in range(n - 1):
        step = np.eye(4)
        step[:3, :3] = Rotation.from_rotvec(rng.normal(scale=turn, size=3)).as_matrix()
        step[:3, 3] = np.array([0.0, 0.0, 1.0]) + rng.normal(scale=0.2, size=3)
        err = np.eye(4)
        err[:3, :3] = Rotation.from_rotvec(rng.normal(scale=noise / 10, size=3)).as_matrix()
        err[:3, 3] = rng.normal(scale=noise, size=3)
        gt.append(gt[-1] @ step)
        est.append(est[-1] @ step @ err)
    return np.stack(gt), np.stack(est)


rigid_motions = st.integers(0, 2**32 - 1).map(lambda seed: random_rigid(np.random.default_rng(seed), 50.0))


@settings(max_examples=EXAMPLES, deadline=None)
@given(trajectory_pairs())
def test_identical_trajectories_have_zero_error(pair: tuple[np.ndarray, np.ndarray]) -> None:
    gt, _ = pair
    for alignment in ("none", "se3", "sim3"):
        r = evaluate(gt, gt, LENGTHS, alignment=alignment)
        assert r.rte_percent < 1e-10
        # The devkit's acos(clamp(...)) turns an identity E_R with round-off into ~sqrt(eps) rad.
        assert r.rre_deg_per_100m < 3e-4
        assert r.ate.rmse < 1e-9
        assert r.rpe_trans.rmse < 1e-10
        assert r.rpe_rot.rmse < 1e-9


@settings(max_examples=EXAMPLES, deadline=None)
@given(trajectory_pairs(), rigid_motions)
def test_relative_errors_invariant_to_global_rigid_motion(pair: tuple[np.ndarray, np.ndarray], G: np.ndarray) -> None:
    gt, est = pair
    a = kitti_segments(gt, est, LENGTHS)
    b = kitti_segments(gt, G @ est, LENGTHS)
    np.testing.assert_allclose(b.t_err, a.t_err, rtol=1e-7, atol=1e-9)
    # The devkit's acos(clamp((tr - 1) / 2)) has a noise floor of ~sqrt(eps) = 2e-8 rad per segment
    # (2.8e-5 deg/100m at 5 m): the tolerances sit ten times above it.
    np.testing.assert_allclose(b.r_err, a.r_err, rtol=1e-6, atol=5e-8)
    assert b.rte_percent == pytest.approx(a.rte_percent, rel=1e-7, abs=1e-9)
    assert b.rre_deg_per_100m == pytest.approx(a.rre_deg_per_100m, rel=1e-6, abs=3e-4)
    for x, y in zip(frame_to_frame_errors(gt, est), frame_to_frame_errors(gt, G @ est)):
        np.testing.assert_allclose(y, x, rtol=1e-7, atol=1e-7)


@settings(max_examples=EXAMPLES, deadline=None)
@given(trajectory_pairs(), rigid_motions)
def test_se3_ate_invariant_to_global_rigid_motion(pair: tuple[np.ndarray, np.ndarray], G: np.ndarray) -> None:
    gt, est = pair
    assert ate_rmse(gt, G @ est, "se3") == pytest.approx(ate_rmse(gt, est, "se3"), rel=1e-6, abs=1e-8)


@settings(max_examples=EXAMPLES, deadline=None)
@given(trajectory_pairs(), rigid_motions, st.floats(0.05, 20.0))
def test_sim3_ate_invariant_to_scaling_the_estimate(
    pair: tuple[np.ndarray, np.ndarray], G: np.ndarray, scale: float
) -> None:
    gt, est = pair
    moved = G @ est
    moved[:, :3, 3] *= scale
    assert ate_rmse(gt, moved, "sim3") == pytest.approx(ate_rmse(gt, est, "sim3"), rel=1e-6, abs=1e-8)


@settings(max_examples=EXAMPLES, deadline=None)
@given(trajectory_pairs())
def test_alignment_never_increases_ate(pair: tuple[np.ndarray, np.ndarray]) -> None:
    gt, est = pair
    none, se3, sim3 = (ate_rmse(gt, est, a) for a in ("none", "se3", "sim3"))
    assert sim3 <= se3 + 1e-9 and se3 <= none + 1e-9


def _line(n: int) -> np.ndarray:
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, 2, 3] = np.arange(n, dtype=np.float64)
    return poses


def _with(poses: np.ndarray, index: tuple, value: float) -> np.ndarray:
    out = poses.copy()
    out[index] = value
    return out


def _scaled_rotation(poses: np.ndarray) -> np.ndarray:
    out = poses.copy()
    out[3, :3, :3] *= 1.1
    return out


GT = _line(30)
DEGENERATE = {
    "two poses for se3 alignment": (lambda: ate_rmse(GT[:2], GT[:2], "se3"), "at least 3 poses"),
    "two poses for sim3 alignment": (lambda: ate_rmse(GT[:2], GT[:2], "sim3"), "at least 3 poses"),
    "one pose": (lambda: ate_rmse(GT[:1], GT[:1], "none"), "at least 2 poses"),
    "lengths longer than the path": (lambda: kitti_segments(GT, GT, [30.0, 100.0]), "no KITTI segment fits"),
    "mismatched counts": (lambda: evaluate(GT, GT[:-1], [5.0]), "30 poses but the estimate has 29"),
    "NaN in the estimate": (lambda: evaluate(GT, _with(GT, (4, 0, 3), np.nan), [5.0]), "pose 4 has non-finite"),
    "inf in the ground truth": (lambda: evaluate(_with(GT, (2, 1, 1), np.inf), GT, [5.0]), "pose 2 has non-finite"),
    "wrong shape": (lambda: evaluate(GT[:, :3, :], GT, [5.0]), "(N, 4, 4)"),
    "non-rigid rotation": (lambda: evaluate(GT, _scaled_rotation(GT), [5.0]), "pose 3 has a non-rigid"),
    "bad last row": (lambda: evaluate(GT, _with(GT, (1, 3, 0), 1.0), [5.0]), "last row"),
    "non-positive length": (lambda: evaluate(GT, GT, [0.0, 5.0]), "positive"),
    "duplicate lengths": (lambda: evaluate(GT, GT, [5.0, 5.0]), "distinct"),
    "no lengths": (lambda: evaluate(GT, GT, []), "non-empty"),
    "zero step size": (lambda: kitti_segments(GT, GT, [5.0], step_size=0), "step size"),
    "unknown alignment": (lambda: align_trajectory(GT, GT, "sim2"), "unknown alignment"),  # type: ignore[arg-type]
    "all positions coincide": (lambda: ate_rmse(np.tile(np.eye(4), (5, 1, 1)), GT[:5], "se3"), "coincide"),
    "umeyama shape mismatch": (lambda: umeyama(np.zeros((5, 3)), np.zeros((4, 3)), False), "equal size"),
}


@pytest.mark.parametrize("case", sorted(DEGENERATE))
def test_degenerate_input_raises_a_clear_value_error(case: str) -> None:
    call, message = DEGENERATE[case]
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        call()
