"""The docvo pytest plugin (entry point ``pytest11: docvo``), for testing a pose-correction method
with the testbed's rendered problems.

* ``--docvo-method SPEC``: the method the packaged property suite (``pytest --pyargs
  docvo.testing.method_suite``) and the ``docvo_method`` fixture use (default ``doc``); a built-in
  name or an import path ``package.module:Name`` / ``path/to/file.py:Name``.
* fixtures: ``docvo_method`` (that method), ``docvo_gl`` (the off-screen GL renderer's name; skips the
  test, with the reason, where there is none), ``docvo_render_cache`` (the cache directory of
  :mod:`docvo.testing.rendered`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("docvo", "docvo pose-correction testbed")
    group.addoption("--docvo-method", default="doc", metavar="SPEC",
                    help="method for docvo's property suite and the docvo_method fixture (a built-in name or an import path)")


def gl_renderer_or_skip() -> str:
    """The off-screen GL renderer string; ``pytest.skip`` with the reason where no context can be
    made (docvo's own suite uses it for its ``gl`` marker)."""
    from sim.camera import PinholeCamera
    from sim.gl import GLUnavailableError
    from sim.render import Renderer
    from sim.scenes import build_scene

    try:
        with Renderer(build_scene("plane", 0, texture_size=16), PinholeCamera.default(8, 8)) as r:
            return r.gl_info["renderer"]
    except GLUnavailableError as exc:
        pytest.skip(f"no off-screen OpenGL context: {exc}")


@pytest.fixture(scope="session")
def docvo_gl() -> str:
    """The off-screen GL renderer string; skips the test with the reason where there is none."""
    return gl_renderer_or_skip()


@pytest.fixture(scope="session")
def docvo_method(request: pytest.FixtureRequest) -> Any:
    """The method ``--docvo-method`` names (:func:`docvo.vo.method_registry.make_method`)."""
    from docvo.vo.method_registry import make_method

    return make_method(request.config.getoption("--docvo-method"))


@pytest.fixture(scope="session")
def docvo_render_cache() -> Path:
    from docvo.testing.rendered import cache_dir

    return cache_dir()
