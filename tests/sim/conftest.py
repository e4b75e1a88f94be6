"""Shared fixtures for the sim tests: GL availability, tiny scenes."""

from __future__ import annotations

import numpy as np
import pytest

from sim.camera import PinholeCamera
from sim.gl import GLUnavailableError
from sim.scenes.base import Scene, SceneObject


@pytest.fixture(scope="session")
def gl_context() -> str:
    """The GL renderer string; skips the test when no off-screen context can be made."""
    from sim.render import Renderer
    from sim.scenes import build_scene

    try:
        with Renderer(build_scene("plane", 0, texture_size=16), PinholeCamera.default(8, 8)) as r:
            return r.gl_info["renderer"]
    except GLUnavailableError as exc:
        pytest.skip(f"no off-screen OpenGL context: {exc}")


@pytest.fixture(autouse=True)
def _require_gl(request: pytest.FixtureRequest) -> None:
    if request.node.get_closest_marker("gl"):
        request.getfixturevalue("gl_context")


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
