"""sim.path: a planar path integrated from its curvature, parametrised by arc length, and the frames
that ride it (x forward, y left, z up)."""

from __future__ import annotations

import numpy as np
import pytest

from sim.path import Path2D


def test_a_constant_curvature_path_is_a_circle_arc():
    """Curvature 1/R over a quarter circle ends at (R, R) heading +y; arc length is sampled every ``ds``."""
    R = 20.0
    path = Path2D.from_curvature(np.pi / 2 * R, 1 / R, ds=0.05)
    xy, heading = path.at(path.length)
    assert np.allclose(np.diff(path.s), 0.05) and path.length >= np.pi / 2 * R
    assert np.allclose(xy, [R * np.sin(path.length / R), R * (1 - np.cos(path.length / R))], atol=1e-6)
    assert heading == pytest.approx(path.length / R)


def test_frames_ride_the_path_at_the_lateral_offset():
    """On a straight path along +x, a frame at ``s`` sits at (s, lateral, z) with x forward and z up."""
    path = Path2D.from_curvature(10.0)
    T = path.frame(np.array([2.0, 5.0]), lateral=1.5, z=0.3)
    assert T.shape == (2, 4, 4)
    assert np.allclose(T[:, :3, 3], [[2.0, 1.5, 0.3], [5.0, 1.5, 0.3]]) and np.allclose(T[:, :3, :3], np.eye(3))


def test_outside_the_path_and_bad_sizes_are_refused():
    """An arc length past the end, or a path of no length, is a ValueError saying which."""
    path = Path2D.from_curvature(10.0)
    with pytest.raises(ValueError, match="arc length outside"):
        path.at(10.5)
    with pytest.raises(ValueError, match="must be positive"):
        Path2D.from_curvature(0.0)
