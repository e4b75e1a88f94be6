"""Scene library: procedural, seeded scenes listed by name.

    >>> from sim.scenes import list_scenes, build_scene
    >>> list_scenes()
    ['boxes', 'plane', 'room', 'street']
    >>> scene = build_scene("boxes", seed=0, n_boxes=3)

Each scene has a frozen parameter dataclass with documented defaults (``scene_params(name)``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from sim.scenes import boxes, plane, room, street
from sim.scenes.base import DirectionalLight, Scene, SceneObject

_REGISTRY: dict[str, tuple[type, Callable[[int, Any], Scene]]] = {
    "plane": (plane.PlaneParams, plane.build),
    "boxes": (boxes.BoxesParams, boxes.build),
    "street": (street.StreetParams, street.build),
    "room": (room.RoomParams, room.build),
}

__all__ = ["DirectionalLight", "Scene", "SceneObject", "build_scene", "check_params", "list_scenes", "scene_params"]


def list_scenes() -> list[str]:
    """Names of the registered scenes, sorted."""
    return sorted(_REGISTRY)


def scene_params(name: str) -> type:
    """The parameter dataclass of scene ``name`` (its docstring documents every field)."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown scene {name!r}; available scenes: {', '.join(list_scenes())}")
    return _REGISTRY[name][0]


def build_scene(name: str, seed: int = 0, **params: Any) -> Scene:
    """Build scene ``name`` with an explicit ``seed`` and parameter overrides.

    Raises:
        ValueError: unknown scene name (the message lists the available ones) or unknown parameter.
    """
    cls = check_params(name, params)
    return _REGISTRY[name][1](int(seed), cls(**params))


def check_params(name: str, params: dict[str, Any]) -> type:
    """The parameter dataclass of scene ``name`` after checking that it has every key of
    ``params``; ``ValueError`` (listing the scenes or the parameters) otherwise."""
    cls = scene_params(name)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(params) - set(fields))
    if unknown:
        raise ValueError(f"scene {name!r} has no parameter(s) {unknown}; its parameters are {list(fields)}")
    for key, value in params.items():
        _check_value(name, key, value, fields[key].default)
    return cls


#: Object counts (``n_*``) and textures beyond these make a render take hours (a billion moving
#: cars rendered forever): refused.  A spacing (m) below the minimum multiplies objects the same way
#: (0 means "none" where the scene says so).
MAX_OBJECTS = 1000
TEXTURE_SIZES = (8, 4096)
MIN_SPACING_M = 0.5
MAX_LENGTH_M = 20000.0
#: Sizes (m) below which a scene cannot place its contents (the room keeps furniture 1 m from each
#: wall): scene -> parameter -> smallest value, exclusive.
MIN_SIZE_M = {"room": {"width": 2.0, "depth": 2.0, "height": 0.0}}


def _check_value(scene: str, key: str, value: Any, default: Any) -> None:
    """``value`` of parameter ``key`` has its default's type, is finite and within the bounds above."""
    where = f"scene {scene!r} parameter {key}={value!r}"
    if isinstance(default, bool):
        ok = isinstance(value, bool)
        kind = "true or false"
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
        kind = "an integer"
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        kind = "a finite number"
    elif isinstance(default, str):
        ok, kind = isinstance(value, str), "a string"
    elif isinstance(default, tuple):
        ok = (isinstance(value, (list, tuple)) and len(value) == len(default)
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value))
        kind = f"{len(default)} finite numbers"
    else:
        return
    if not ok:
        raise ValueError(f"{where}: expected {kind} (the default is {default!r})")
    if key.startswith("n_") and not 0 <= value <= MAX_OBJECTS:
        raise ValueError(f"{where}: expected a count in [0, {MAX_OBJECTS}]")
    if key == "texture_size" and not TEXTURE_SIZES[0] <= value <= TEXTURE_SIZES[1]:
        raise ValueError(f"{where}: expected a texture size in [{TEXTURE_SIZES[0]}, {TEXTURE_SIZES[1]}] pixels")
    if key.endswith("_spacing") and not (value >= MIN_SPACING_M or (value == 0 and default == 0)):
        least = f">= {MIN_SPACING_M} m" + (" (or 0: none)" if default == 0 else "")
        raise ValueError(f"{where}: expected a spacing {least}")
    if key == "length" and not 0 < value <= MAX_LENGTH_M:
        raise ValueError(f"{where}: expected a length in (0, {MAX_LENGTH_M:g}] m")
    least = MIN_SIZE_M.get(scene, {}).get(key)
    if least is not None and not value > least:
        raise ValueError(f"{where}: expected a size above {least:g} m")
    if key.endswith("_max") and isinstance(value, (int, float)) and value < 0:
        raise ValueError(f"{where}: expected a value >= 0")
    if key.endswith(("_prob", "_share")) and not 0 <= value <= 1:
        raise ValueError(f"{where}: expected a probability in [0, 1]")
