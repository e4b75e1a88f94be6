"""The toy campaign tasks (docvo.testing.campaign_tasks) the execution tests run on Dask: a result
that depends on the seed alone, a completion log, a failing task, a crashing task that never kills
its caller outside a worker, and the thread settings a task sees."""

import numpy as np
import pytest

from docvo.testing.campaign_tasks import failing_task, kill_own_process, seeded_eigenvalues, thread_settings
from docvo.threads import THREAD_VARIABLES


def test_seeded_eigenvalues_depend_on_the_seed_only_and_log_each_call(tmp_path):
    """Two calls with one seed give equal arrays, another seed differs; each call appends its seed to the log."""
    log = tmp_path / "log"
    a, b, c = (seeded_eigenvalues(s, size=8, log=str(log)) for s in (3, 3, 4))
    assert a["seed"] == 3 and a["eigenvalues"].shape == (3,) and a["corner"].shape == (2, 2)
    assert np.array_equal(a["eigenvalues"], b["eigenvalues"]) and a["trace"] == b["trace"]
    assert not np.array_equal(a["eigenvalues"], c["eigenvalues"])
    assert log.read_text().splitlines() == ["3", "3", "4"]


def test_failing_and_crashing_tasks_raise_here():
    """The failing task raises its message; the worker-killing task raises instead outside a Dask worker."""
    with pytest.raises(ValueError, match="a cell with a bug"):
        failing_task("a cell with a bug")
    with pytest.raises(RuntimeError, match="only on a Dask worker"):
        kill_own_process()


def test_thread_settings_report_torch_numba_and_every_variable():
    """Positive torch and numba thread counts and one entry per thread variable."""
    s = thread_settings()
    assert s["torch"] >= 1 and s["numba"] >= 1 and set(s["environment"]) == set(THREAD_VARIABLES)
