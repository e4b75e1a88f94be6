"""The analytic corridor: a seeded sequence of the Sequence interface, sky as depth 0, exact geometry."""

import numpy as np
import pytest
import torch

from docvo.geometry.warp import inverse_warp
from docvo.synthetic.corridor import corridor_sequence


@pytest.fixture(scope="module")
def seq():
    return corridor_sequence(3, (48, 16), seed=1)


def test_frames_have_the_interface_shapes_and_ranges(seq):
    """Images ``(H, W, 3)`` float32 in [0, 1], depth ``(H, W)`` float32 >= 0, rigid float64 poses."""
    W, H = seq.size
    assert len(seq) == 3 and seq.K.shape == (3, 3) and seq.poses.shape == (3, 4, 4)
    for i in range(len(seq)):
        img, d = seq.image(i), seq.depth(i)
        assert img.shape == (H, W, 3) and img.dtype == np.float32 and 0 <= img.min() and img.max() <= 1
        assert d.shape == (H, W) and d.dtype == np.float32 and (d >= 0).all() and (d > 0).any()
    R = seq.poses[:, :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    with pytest.raises(IndexError):
        seq.image(3)


def test_same_seed_same_frames(seq):
    again = corridor_sequence(3, (48, 16), seed=1)
    np.testing.assert_array_equal(again.image(2), seq.image(2))
    np.testing.assert_array_equal(again.poses, seq.poses)
    assert not np.array_equal(corridor_sequence(3, (48, 16), seed=2).image(2), seq.image(2))


def test_true_relative_pose_warps_frame_0_onto_frame_1(seq):
    """Photometric error at the true pose is small on valid pixels (geometry and texture are exact;
    the residual is supersampling and interpolation)."""
    T_prev_cur = torch.from_numpy(np.linalg.inv(seq.poses[0]) @ seq.poses[1])[None]
    prev = torch.from_numpy(seq.image(0)).permute(2, 0, 1)[None].double()
    cur = torch.from_numpy(seq.image(1)).permute(2, 0, 1)[None].double()
    depth = torch.from_numpy(seq.depth(1))[None, None].double()
    warped, valid = inverse_warp(prev, depth, T_prev_cur, torch.from_numpy(seq.K))
    err = (warped - cur).abs().mean(1, keepdim=True)[valid]
    assert valid.float().mean() > 0.3 and err.mean() < 0.05
