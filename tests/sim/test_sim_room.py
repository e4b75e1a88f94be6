"""sim.scenes.room: a closed room of ``width x depth x height`` whose walls, floor and ceiling face
inwards, furniture in the counts asked for inside it, and a default camera that wanders inside it."""

from __future__ import annotations

import numpy as np

from sim.scenes import build_scene


def test_the_room_is_closed_faces_inwards_and_holds_everything():
    """Every vertex lies within the room's box; the six boundary quads' normals point to its centre;
    tables, shelves, boxes and posters come in the counts asked for."""
    W, D, H = 6.0, 5.0, 2.5
    scene = build_scene("room", 1, width=W, depth=D, height=H, n_tables=1, n_shelves=3, n_boxes=2, n_posters=2, texture_size=16)
    centre = np.array([0.0, 0.0, H / 2])
    for o in scene.objects:
        v = o.mesh.vertices @ o.T_w_o[:3, :3].T + o.T_w_o[:3, 3]
        assert (np.abs(v[:, 0]) <= W / 2 + 1e-9).all() and (np.abs(v[:, 1]) <= D / 2 + 1e-9).all(), o.name
        assert (v[:, 2] >= -1e-9).all() and (v[:, 2] <= H + 1e-9).all(), o.name
        if o.name in ("floor", "ceiling") or o.name.startswith("wall_"):
            n = o.mesh.normals @ o.T_w_o[:3, :3].T
            assert (np.einsum("vi,vi->v", n, centre - v) > 0).all(), o.name
    names = [o.name for o in scene.objects]
    for kind, n in (("table", 1), ("shelf", 3), ("box", 2), ("poster", 2)):
        assert sum(name.rstrip("0123456789") == kind for name in names) == n, kind


def test_the_default_camera_stays_inside():
    """The default camera's positions stay inside the room, away from its walls."""
    scene = build_scene("room", 0, texture_size=16)
    p = scene.params
    eye = scene.default_trajectory(120)[:, :3, 3]
    assert (np.abs(eye[:, 0]) < p.width / 2).all() and (np.abs(eye[:, 1]) < p.depth / 2).all()
    assert (eye[:, 2] > 0).all() and (eye[:, 2] < p.height).all()
