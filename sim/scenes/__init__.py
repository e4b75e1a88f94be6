"""Scene library: procedural, seeded scenes listed by name.

    >>> from sim.scenes import list_scenes, build_scene
    >>> list_scenes()
    ['boxes', 'plane', 'room', 'street']
    >>> scene = build_scene("boxes", seed=0, n_boxes=3)

Each scene has a frozen parameter dataclass with documented defaults (``scene_params(name)``).
"""

from __future__ import annotations

import dataclasses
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
    allowed = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise ValueError(f"scene {name!r} has no parameter(s) {unknown}; its parameters are {allowed}")
    return cls
