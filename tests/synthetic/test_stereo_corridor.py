"""The stereo corridor (docvo.synthetic.stereo_corridor): frames of the training interface's shapes,
poses that start at the identity and move ``step`` forward, the ground 1.5 m below the camera, and a
right image that is the left one seen from ``baseline`` metres along +x."""

import numpy as np
import pytest
import torch

from docvo.geometry.warp import inverse_warp
from docvo.synthetic.stereo_corridor import StereoCorridor


@pytest.fixture(scope="module")
def seq():
    return StereoCorridor(n=3, H=24, W=64, baseline=0.5, step=0.4, seed=1)


def test_frames_have_the_interface_shapes_and_ranges(seq):
    """Left and right images ``(H, W, 3)`` float32 in [0, 1], left depth ``(H, W)`` float32 >= 0."""
    assert len(seq) == 3 and seq.size == (64, 24) and seq.K.shape == (3, 3)
    for img in (seq.image(1), seq.image_right(1)):
        assert img.shape == (24, 64, 3) and img.dtype == np.float32 and 0 <= img.min() and img.max() <= 1
    d = seq.depth(1)
    assert d.shape == (24, 64) and d.dtype == np.float32 and (d >= 0).all() and (d > 0).all()


def test_poses_start_at_the_identity_and_move_step_forward(seq):
    """``T_w_c`` rigid, the first the identity, each next one about ``step`` further along +z."""
    P = seq.poses
    np.testing.assert_allclose(P[0], np.eye(4), atol=1e-12)
    R = P[:, :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    assert np.allclose(np.diff(P[:, 2, 3]), 0.4, atol=1e-3)


def test_the_ground_lies_1_5_m_below_the_first_camera(seq):
    """The middle of frame 0's bottom row (the outer columns see the side walls) back-projects to
    y = 1.5 m (image y points down; pixel centres at integer coordinates)."""
    K, v = seq.K, 23
    y = seq.depth(0)[v, 16:48] * (v - K[1, 2]) / K[1, 1]
    np.testing.assert_allclose(y, 1.5, atol=1e-4)


def test_the_right_image_is_the_left_seen_from_the_baseline(seq):
    """Warping the right image into the left camera with ``T_right_left`` (translation -baseline along
    x) and the left depth reproduces the left image on the pixels both see (mean error 0.03 here;
    the wrong sign of the baseline gives 0.08)."""
    T_right_left = torch.eye(4, dtype=torch.float64)[None]
    T_right_left[0, 0, 3] = -seq.baseline
    right = torch.from_numpy(seq.image_right(1)).permute(2, 0, 1)[None].double()
    left = torch.from_numpy(seq.image(1)).permute(2, 0, 1)[None].double()
    depth = torch.from_numpy(seq.depth(1))[None, None].double()
    warped, valid = inverse_warp(right, depth, T_right_left, torch.from_numpy(seq.K))
    err = (warped - left).abs().mean(1, keepdim=True)[valid]
    assert valid.float().mean() > 0.5 and err.mean() < 0.05
