"""Fixtures of the notebook tests: GL availability (the notebooks render scenes)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def gl_context() -> str:
    """The GL renderer string; skips the test when no off-screen context can be made."""
    from sim.camera import PinholeCamera
    from sim.gl import GLUnavailableError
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
