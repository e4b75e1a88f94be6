"""sim.scenes.boxes: a ground, a back wall at ``wall_distance``, ``n_boxes`` static boxes standing on
the ground in their stated region, and ``n_moving`` boxes crossing at ``moving_speed``; counts below 0
are refused."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import build_scene


def test_static_boxes_stand_on_the_ground_in_their_region():
    """Box centres lie in x [4, 12] m, y [-4, 4] m, each box's lowest vertex at z = 0; the wall at its distance."""
    scene = build_scene("boxes", 3, n_boxes=4, wall_distance=14.0, texture_size=16)
    boxes = [o for o in scene.objects if o.name.startswith("box")]
    assert len(boxes) == 4 and not scene.has_dynamic
    for o in boxes:
        x, y = o.T_w_o[:2, 3]
        assert 4 <= x <= 12 and -4 <= y <= 4
        world = o.mesh.vertices @ o.T_w_o[:3, :3].T + o.T_w_o[:3, 3]
        assert world[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    wall = next(o for o in scene.objects if o.name == "wall")
    assert wall.T_w_o[0, 3] == 14.0


def test_moving_boxes_cross_at_their_speed():
    """Each moving box moves along world y at ``moving_speed`` m/s, towards the other side."""
    scene = build_scene("boxes", 0, n_boxes=0, n_moving=2, moving_speed=3.0, texture_size=16)
    movers = [o for o in scene.objects if o.dynamic]
    assert len(movers) == 2 and scene.has_dynamic
    for o in movers:
        P = o.poses(np.array([0.0, 1.0]))
        step = P[1, :3, 3] - P[0, :3, 3]
        assert np.allclose(np.abs(step), [0.0, 3.0, 0.0]) and np.sign(step[1]) == -np.sign(P[0, 1, 3])


def test_negative_counts_are_refused():
    """A negative number of boxes is a ValueError."""
    with pytest.raises(ValueError):
        build_scene("boxes", 0, n_moving=-1, texture_size=16)
