"""Shared helpers for the sim tests: tiny scenes (GL availability is in tests/conftest.py)."""

from __future__ import annotations

import numpy as np
from sim.scenes.base import Scene, SceneObject


def constant_texture(rgb: tuple[int, int, int], size: int = 8) -> np.ndarray:
    return np.broadcast_to(np.array(rgb, np.uint8), (size, size, 3)).copy()


def make_scene(objects: list[SceneObject], textures: dict[str, np.ndarray],
               background: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> Scene:
    """A scene from explicit objects (no default trajectory)."""
    def no_trajectory(n: int) -> np.ndarray:
        raise AssertionError("test scene has no trajectory")

    return Scene("test", None, 0, objects, textures, no_trajectory, background=background)


def pose(R: np.ndarray | None = None, t: tuple[float, float, float] = (0, 0, 0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = t
    return T
