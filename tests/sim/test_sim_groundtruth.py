"""sim.groundtruth on analytic depth maps (no rendering): back-projection inverts the pinhole, the flow
of a plane under a known camera motion, occlusion behind nearer geometry of the previous frame, moving
objects' own motion, and depth edges that ignore slanted planes. The same ground truth on rendered
sequences, against an independent warp, is tested in ``test_sim_sequence.py``."""

from __future__ import annotations

import numpy as np
import pytest

from sim.groundtruth import backproject, depth_edges, pair_ground_truth

H, W = 12, 16
K = np.array([[20.0, 0.0, 7.5], [0.0, 20.0, 5.5], [0.0, 0.0, 1.0]])


def translation(x: float) -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = x
    return T


def test_backproject_inverts_the_projection():
    """Points have z = depth and project back to their own pixel (pixel centres at integers)."""
    depth = np.full((H, W), 3.0)
    p = backproject(depth, K)
    assert p.shape == (H, W, 3) and np.allclose(p[..., 2], 3.0)
    u = K[0, 0] * p[..., 0] / p[..., 2] + K[0, 2]
    v = K[1, 1] * p[..., 1] / p[..., 2] + K[1, 2]
    assert np.allclose(u, np.arange(W)[None]) and np.allclose(v, np.arange(H)[:, None])


def test_flow_of_a_wall_under_a_sideways_step():
    """A wall 4 m ahead, the current camera 0.4 m right of the previous: flow ``(fx 0.4 / 4, 0)`` =
    (2, 0) px everywhere, the points past the previous image's right edge out of view, none occluded."""
    wall = np.full((H, W), 4.0)
    gt = pair_ground_truth(wall, wall, K, translation(0.4), np.eye(4))
    assert np.allclose(gt.flow[..., 0], 2.0) and np.allclose(gt.flow[..., 1], 0.0) and np.allclose(gt.z_prev, 4.0)
    assert gt.in_view[:, : W - 2].all() and not gt.in_view[:, W - 2 :].any()
    assert not gt.occlusion.any()


def test_points_behind_nearer_geometry_of_the_previous_frame_are_occluded():
    """An object 1 m ahead in the previous frame's columns 4-9 hides the wall there: a current pixel is
    occluded when all four previous pixels around where it lands are nearer (columns 4-8; column 9's
    footprint reaches the wall at 10), and those landing on a depth edge straddle it."""
    wall = np.full((H, W), 4.0)
    prev = wall.copy()
    prev[:, 4:10] = 1.0
    gt = pair_ground_truth(wall, prev, K, np.eye(4), np.eye(4))
    assert np.array_equal(gt.occlusion.any(0), np.isin(np.arange(W), range(4, 9)))
    assert gt.straddle[:, 3].all() and not gt.straddle[:, 0].any()


def test_moving_objects_follow_their_own_motion():
    """A label's pixels move with its world motion, the others stay static; motions need labels."""
    wall = np.full((H, W), 4.0)
    labels = np.zeros((H, W), int)
    labels[:, :8] = 1
    gt = pair_ground_truth(wall, wall, K, np.eye(4), np.eye(4), labels_cur=labels, motions={1: translation(-0.2)})
    assert np.allclose(gt.flow[:, :8, 0], -1.0) and np.allclose(gt.flow[:, 8:], 0.0)
    with pytest.raises(ValueError, match="motions need labels_cur"):
        pair_ground_truth(wall, wall, K, np.eye(4), np.eye(4), motions={1: np.eye(4)})


def test_depth_edges_mark_steps_and_holes_but_not_slanted_planes():
    """A plane however slanted (inverse depth affine in the pixel) has no edge; a depth step and the
    border of "no geometry" are marked with their neighbours."""
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    slanted = 1.0 / (0.05 + 0.04 * u + 0.03 * v)
    assert not depth_edges(slanted).any()
    step = np.full((H, W), 4.0)
    step[:, 8:] = 2.0
    assert np.array_equal(depth_edges(step).any(0), np.isin(np.arange(W), range(6, 10)))
    hole = np.full((H, W), 4.0)
    hole[:, :3] = 0.0
    assert depth_edges(hole)[:, 2:4].all() and not depth_edges(hole)[:, 6:].any()
