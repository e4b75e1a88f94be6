"""sim.trajectories: conventions (OpenCV camera, z along the road, y down), speed, smoothness,
validation of user poses."""

from __future__ import annotations

import numpy as np
import pytest

from sim import trajectories
from sim.path import Path2D


def _is_rigid(T: np.ndarray) -> bool:
    R = T[..., :3, :3]
    return np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-9) and np.allclose(np.linalg.det(R), 1)


def test_driving_follows_the_road_at_about_one_metre_per_frame():
    """Camera z points along the road's heading, camera y points down (world -z), ~1 m/frame,
    small pitch and roll."""
    path = Path2D.from_curvature(200.0, 1 / 60.0)
    T = trajectories.driving(path, 100, seed=0)
    assert _is_rigid(T)
    step = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1)
    assert 0.85 < step.mean() < 1.15 and step.min() > 0.7
    fwd_road = np.diff(T[:, :3, 3], axis=0)
    fwd_road /= np.linalg.norm(fwd_road, axis=1, keepdims=True)
    cos = np.einsum("ij,ij->i", T[:-1, :3, 2], fwd_road)
    assert cos.min() > np.cos(np.deg2rad(3))
    assert np.all(T[:, 2, 1] < -np.cos(np.deg2rad(2)))      # camera y ~ world -z (down)
    assert np.allclose(T[:, 2, 3], 1.65, atol=1e-9)


def test_handheld_is_smooth_6dof():
    T = trajectories.handheld(200, 3, np.zeros(3), np.array([1.0, 1.0, 0.3]))
    assert _is_rigid(T)
    step = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1)
    assert step.max() < 0.2 and step.mean() > 0.005
    rel = np.linalg.inv(T[:-1]) @ T[1:]
    angle = np.arccos(np.clip((np.trace(rel[:, :3, :3], axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert np.rad2deg(angle).max() < 10 and np.rad2deg(angle).mean() > 0.1


def test_look_at_is_opencv():
    T = trajectories.look_at(np.zeros(3), np.array([1.0, 0.0, 0.0]))
    assert np.allclose(T[:3, :3], [[0, 0, 1], [-1, 0, 0], [0, -1, 0]])   # x right=-y, y down=-z, z fwd=+x


def test_user_poses_are_validated():
    assert trajectories.from_poses(np.tile(np.eye(4)[:3], (2, 1, 1))).shape == (2, 4, 4)
    bad = np.tile(np.eye(4), (2, 1, 1))
    bad[1, 0, 0] = 2.0
    with pytest.raises(ValueError, match=r"poses \[1\]"):
        trajectories.from_poses(bad)
