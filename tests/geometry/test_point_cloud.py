"""geometry.point_cloud: a frame's points back-project its planar depth through K, keep the stride's
valid pixels with their colours, and a map moves each frame's points by that frame's pose."""

import numpy as np
import pytest

from docvo.geometry.point_cloud import PointCloud, assemble_map, frame_points

K = np.array([[50.0, 0.0, 11.5], [0.0, 50.0, 7.5], [0.0, 0.0, 1.0]])


def _frame(H: int = 16, W: int = 24) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    depth = rng.uniform(1.0, 40.0, (H, W)).astype(np.float32)
    depth[0, :5] = 0.0  # no geometry
    return rng.uniform(0, 1, (H, W, 3)).astype(np.float32), depth


def test_points_reproject_to_their_pixels_at_their_depth():
    """Each point has z = its pixel's planar depth and projects back onto that pixel centre."""
    image, depth = _frame()
    f = frame_points(image, depth, K, stride=1, max_depth=1e9)
    keep = depth > 0
    assert isinstance(f, PointCloud) and len(f) == int(keep.sum())
    assert f.points.dtype == np.float32 and f.colors.dtype == np.uint8
    np.testing.assert_allclose(f.points[:, 2], depth[keep], rtol=1e-6)
    uv = f.points[:, :2] / f.points[:, 2:] * K[[0, 1], [0, 1]] + K[:2, 2]
    v, u = np.nonzero(keep)
    np.testing.assert_allclose(uv, np.column_stack([u, v]), atol=1e-3)
    np.testing.assert_array_equal(f.colors, (image[keep] * 255 + 0.5).astype(np.uint8))


def test_stride_and_max_depth_select_the_pixels():
    """Every stride-th pixel in both directions with 0 < depth <= max_depth; stride 0 is refused."""
    image, depth = _frame()
    f = frame_points(image, depth, K, stride=4, max_depth=20.0)
    grid = np.zeros(depth.shape, bool)
    grid[::4, ::4] = True
    assert len(f) == int(((depth > 0) & (depth <= 20.0) & grid).sum())
    assert f.points[:, 2].max() <= 20.0
    with pytest.raises(ValueError, match="stride"):
        frame_points(image, depth, K, stride=0)


def test_a_map_moves_each_frame_by_its_pose():
    """p_e = T_e_c p_c per frame, frames joined in order; lengths must agree; no frames, no points."""
    image, depth = _frame()
    f = frame_points(image, depth, K, stride=2)
    T = np.eye(4)
    T[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = (1.0, 2.0, 3.0)
    cloud = assemble_map([f, f], np.stack([np.eye(4), T]))
    np.testing.assert_array_equal(cloud.points[: len(f)], f.points)
    np.testing.assert_allclose(cloud.points[len(f):], f.points @ T[:3, :3].T + T[:3, 3], atol=1e-5)
    np.testing.assert_array_equal(cloud.colors, np.concatenate([f.colors, f.colors]))
    with pytest.raises(ValueError, match="poses"):
        assemble_map([f], np.tile(np.eye(4), (2, 1, 1)))
    assert len(assemble_map([], np.zeros((0, 4, 4)))) == 0
