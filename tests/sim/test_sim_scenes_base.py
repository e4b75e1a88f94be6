"""sim.scenes.base: a scene's objects have unique names and known textures, a static object keeps its
pose at every time, a moving one follows its motion, and the scene says whether it has either kind."""

from __future__ import annotations

import numpy as np
import pytest

from sim import meshes
from sim.scenes.base import Scene, SceneObject

TEXTURE = {"grey": np.full((4, 4, 3), 128, np.uint8)}


def scene(objects, textures=TEXTURE):
    return Scene(name="test", params=None, seed=0, objects=objects, textures=textures, default_trajectory=lambda n, fps: np.eye(4))


def test_static_and_moving_objects():
    """A static object's poses are its ``T_w_o`` at every time; a moving one's are its motion's; the
    scene counts faces and reports dynamic and glossy objects."""
    T = np.eye(4)
    T[:3, 3] = (1.0, 2.0, 3.0)

    def slide(t):
        P = np.tile(np.eye(4), (len(t), 1, 1))
        P[:, 0, 3] = t
        return P

    still = SceneObject("still", meshes.quad(1.0, 1.0), "grey", T_w_o=T)
    moving = SceneObject("moving", meshes.box((1.0, 1.0, 1.0)), "grey", motion=slide, glossy=True)
    assert np.array_equal(still.poses(np.array([0.0, 5.0])), np.stack([T, T])) and not still.dynamic
    assert np.array_equal(moving.poses(np.array([0.5]))[0, :3, 3], [0.5, 0.0, 0.0]) and moving.dynamic
    s = scene([still, moving])
    assert s.n_faces == 2 + 12 and s.has_dynamic and s.has_glossy
    assert not scene([still]).has_dynamic and not scene([still]).has_glossy


def test_duplicate_names_and_unknown_textures_are_refused():
    """Two objects of one name, or an object whose texture the scene lacks: ValueError naming the scene."""
    q = meshes.quad(1.0, 1.0)
    with pytest.raises(ValueError, match="'test': object names must be unique"):
        scene([SceneObject("a", q, "grey"), SceneObject("a", q, "grey")])
    with pytest.raises(ValueError, match=r"unknown textures \['brick'\]"):
        scene([SceneObject("a", q, "brick")])
