"""Point-cloud map: a frame's points back-project to its planar depth, and assembling moves them by
each frame's pose."""

import numpy as np
import pytest

from docvo.vo.point_cloud import PointCloud, assemble_map, frame_points


def test_point_cloud_geometry(corridor):
    K = corridor.K
    f = frame_points(corridor.image(0), corridor.depth(0), K, stride=1, max_depth=1e9)
    assert len(f) == int((corridor.depth(0) > 0).sum())
    T = np.eye(4)
    T[:3, 3] = (1.0, 2.0, 3.0)
    moved = assemble_map([f], T[None])
    np.testing.assert_allclose(moved.points, f.points + np.array([1, 2, 3], np.float32), atol=1e-5)
    # Projecting the camera-frame points gives back their depth (planar z).
    assert np.allclose(f.points[:, 2], corridor.depth(0)[corridor.depth(0) > 0], rtol=1e-6)
    with pytest.raises(ValueError):
        assemble_map([f], np.tile(np.eye(4), (2, 1, 1)))
    assert len(assemble_map([], np.zeros((0, 4, 4)))) == 0
    assert isinstance(moved, PointCloud)
