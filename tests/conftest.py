"""Test-suite configuration: hypothesis profiles and the ``gl`` marker.

Profiles: ``default`` (fast, used by ``make test``) and ``deep`` (many more examples), selected with
``HYPOTHESIS_PROFILE=deep``.
"""

import os

import pytest
from hypothesis import HealthCheck, settings

from docvo.testing.pytest_plugin import gl_renderer_or_skip

settings.register_profile("default", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("deep", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def gl_context() -> str:
    """The GL renderer string; skips the test when no off-screen context can be made."""
    return gl_renderer_or_skip()


@pytest.fixture(autouse=True)
def _require_gl(request: pytest.FixtureRequest) -> None:
    """Tests marked ``gl`` skip, with the reason, where no off-screen OpenGL context works."""
    if request.node.get_closest_marker("gl"):
        request.getfixturevalue("gl_context")


@pytest.fixture
def one_torch_thread():
    """One torch thread for the test (the pipeline and reliability directories use it for every test):
    the machine is shared, and OpenMP threads competing for its cores make the correction many
    times slower."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)

