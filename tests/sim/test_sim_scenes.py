"""sim.scenes: the registry names its scenes and parameters, and every default trajectory is rigid,
seeded and says how to fix a scene too short for it."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import build_scene, list_scenes


def _is_rigid(T: np.ndarray) -> bool:
    R = T[..., :3, :3]
    return np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-9) and np.allclose(np.linalg.det(R), 1)


@pytest.mark.parametrize("name", ["plane", "boxes", "street", "room"])
def test_default_trajectories_are_rigid_and_seeded(name):
    a = build_scene(name, 7, texture_size=16).default_trajectory(30)
    b = build_scene(name, 7, texture_size=16).default_trajectory(30)
    assert a.shape == (30, 4, 4) and _is_rigid(a) and np.array_equal(a, b)


def test_street_too_short_says_how_to_fix():
    with pytest.raises(ValueError, match="length"):
        build_scene("street", 0, length=50.0, texture_size=16).default_trajectory(100)


def test_unknown_scene_lists_the_names():
    with pytest.raises(ValueError) as info:
        build_scene("castle")
    for name in list_scenes():
        assert name in str(info.value)
    with pytest.raises(ValueError, match="has no parameter"):
        build_scene("boxes", n_boxs=3)
