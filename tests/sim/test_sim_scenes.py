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
    """Property: a street too short for the frames names the length to set, in the CLI's KEY=VALUE
    form, and the length it names is within the scene's limit and long enough (issue 37: it
    suggested a Python dict, above the 20 km limit, for 10^9 frames)."""
    with pytest.raises(ValueError, match=r"set the scene parameter length=(\d+) \(docvo render --param length=\1") as caught:
        build_scene("street", 0, length=50.0, texture_size=16).default_trajectory(100)
    need = float(caught.value.args[0].split("length=")[1].split(" ")[0])
    build_scene("street", 0, length=need, texture_size=16).default_trajectory(100)


def test_street_beyond_the_length_limit_says_how_many_frames_fit():
    """Property: frames no street can hold (its length is at most 20 km) are refused with the most
    frames that fit, which then render."""
    street = build_scene("street", 0, texture_size=16)
    with pytest.raises(ValueError, match=r"a street holds at most (\d+) frames") as caught:
        street.default_trajectory(10**9)
    most = int(caught.value.args[0].split("at most ")[1].split(" ")[0])
    from sim.scenes import MAX_LENGTH_M

    assert most > 1000 and 1.2 * most + 30 <= MAX_LENGTH_M


@pytest.mark.parametrize("scene, params, words", [
    ("room", {"width": 1.9}, "width=1.9: expected a size above 2 m"),
    ("room", {"depth": 2.0}, "depth=2.0: expected a size above 2 m"),
    ("room", {"height": -1.0}, "height=-1.0: expected a size above 0 m"),
    ("street", {"building_gap_max": -1.0}, "building_gap_max=-1.0: expected a value >= 0"),
])
def test_sizes_a_scene_cannot_hold_are_refused_naming_the_parameter(scene, params, words):
    """Property: a room too small for its furniture (1 m from each wall), a negative height or a
    negative maximum gap is refused naming the parameter (issue 37: numpy's 'high - low < 0', or a
    silent render)."""
    with pytest.raises(ValueError, match=words):
        build_scene(scene, 0, **params)


def test_unknown_scene_lists_the_names():
    with pytest.raises(ValueError) as info:
        build_scene("castle")
    for name in list_scenes():
        assert name in str(info.value)
    with pytest.raises(ValueError, match="has no parameter"):
        build_scene("boxes", n_boxs=3)
