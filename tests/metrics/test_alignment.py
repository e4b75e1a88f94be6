"""Contracts of docvo.metrics.alignment: Umeyama alignment recovers a known similarity, keeps
rotation blocks rigid, fits a straight-line ground truth (where evo refuses), and ``none`` is the
identity. (ATE/RPE after alignment against evo, and the degenerate inputs: tests/metrics/test_trajectory.py
and tests/property/test_trajectory_properties.py.)"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from docvo.metrics.alignment import align_trajectory, umeyama
from docvo.testing.poses import random_rigid, random_walk


def test_alignment_is_the_inverse_of_a_known_similarity() -> None:
    """Sim(3) alignment of a rigidly moved, 2.5x scaled copy finds scale 0.4 and maps it back onto
    the ground truth; ``apply`` moves positions as ``matrix()`` does."""
    gt = random_walk(np.random.default_rng(0), 80, 0.2)
    rng = np.random.default_rng(1)
    S = random_rigid(rng)
    est = S @ gt
    est[:, :3, 3] *= 2.5  # est positions = 2.5 (R p + t)
    fit = align_trajectory(gt, est, "sim3")
    assert fit.scale == pytest.approx(0.4, rel=1e-12)
    assert np.abs(fit.apply(est) - gt).max() < 1e-9
    # apply() moves positions by the similarity matrix() and keeps rotation blocks rigid.
    assert np.abs(fit.apply(est)[:, :, 3] - (fit.matrix() @ est[:, :, 3:])[:, :, 0]).max() < 1e-9


@given(seed=st.integers(0, 2**16), scale=st.floats(0.2, 5.0))
def test_se3_alignment_keeps_the_scale_and_aligned_rotations_rigid(seed: int, scale: float) -> None:
    """SE(3) alignment has scale 1 whatever the estimate's scale, and every aligned rotation block
    stays a rotation (``R^T R = I``, ``det R = 1``)."""
    rng = np.random.default_rng(seed)
    gt = random_walk(rng, 6, 0.2)
    est = random_rigid(rng) @ gt
    est[:, :3, 3] *= scale
    fit = align_trajectory(gt, est, "se3")
    R = fit.apply(est)[:, :3, :3]
    assert fit.scale == 1.0
    assert np.abs(R.transpose(0, 2, 1) @ R - np.eye(3)).max() < 1e-9 and np.abs(np.linalg.det(R) - 1).max() < 1e-9


def test_none_is_the_identity() -> None:
    """``none`` returns the identity similarity and leaves the estimate as it is."""
    gt = random_walk(np.random.default_rng(2), 5, 0.2)
    est = random_rigid(np.random.default_rng(3)) @ gt
    fit = align_trajectory(gt, est, "none")
    assert fit.method == "none" and fit.scale == 1.0 and np.array_equal(fit.matrix(), np.eye(4))
    assert np.array_equal(fit.apply(est), est)


def test_umeyama_fits_points_on_a_line() -> None:
    """A rank-1 covariance (all points on one line, where evo refuses) still gives the exact fit."""
    x = np.column_stack([np.zeros(5), np.zeros(5), np.arange(5.0)])
    S = random_rigid(np.random.default_rng(4))
    y = 3.0 * x @ S[:3, :3].T + S[:3, 3]
    R, t, s = umeyama(x, y, with_scale=True)
    assert s == pytest.approx(3.0, rel=1e-12)
    assert np.abs(s * x @ R.T + t - y).max() < 1e-9 and np.linalg.det(R) == pytest.approx(1.0)


def test_umeyama_refuses_a_sim3_scale_of_coinciding_source_points() -> None:
    """Sim(3) needs the source positions to spread; coinciding ones are a ValueError naming the scale."""
    with pytest.raises(ValueError, match="coincide"):
        umeyama(np.zeros((4, 3)), np.arange(12.0).reshape(4, 3), with_scale=True)
