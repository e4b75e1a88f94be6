"""Test-suite configuration: hypothesis profiles, the ``gl`` marker, and numba's kernel cache
filled before xdist's workers start.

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


def pytest_sessionstart(session: pytest.Session) -> None:
    """Under xdist, the controller fills numba's disk cache of the fused kernels before the workers
    start: two processes side by side, one per dtype the suite uses (float32 and float64), each
    warming every optimiser family (:func:`docvo.correction.warm_up.warm_up`). On a fresh checkout
    the workers, and the CLI, notebook and Dask processes they start, would otherwise each compile
    the same kernels (about 20 s per family and dtype here); with a full cache this costs the two
    processes' start-up (a few seconds)."""
    import subprocess
    import sys

    config = session.config
    if hasattr(config, "workerinput") or getattr(config.option, "dist", "no") == "no":
        return
    code = "import sys, torch; from docvo.correction.warm_up import warm_up; warm_up(dtypes=(getattr(torch, sys.argv[1]),))"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    procs = [subprocess.Popen([sys.executable, "-c", code, dtype], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for dtype in ("float32", "float64")]
    for p in procs:
        try:
            _, err = p.communicate(timeout=600)
        except subprocess.TimeoutExpired:  # the workers then compile what they need themselves
            p.kill()
            _, err = p.communicate()
        if p.returncode != 0:  # the tests would fail on it too, with a test's name: say it once here
            print(f"numba warm-up failed (exit {p.returncode}): {err.strip()[-2000:]}", file=sys.stderr)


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

