"""Campaign execution on Dask: results that do not depend on workers or completion order, retried
after a worker dies, resumed from the store, failures named, one thread a task.

Each Dask test starts its own local cluster (a few seconds each), so that no test depends on another.
"""

import dataclasses
import logging
import os
import pickle
import socket
import subprocess
import sys

import dask
import psutil
import pytest

from docvo.correction.config import DOCConfig
from docvo.study.cell_store import CellStore
from docvo.study.execution import (
    KILL_WORKER_ONCE_VARIABLE,
    THREAD_VARIABLES,
    Execution,
    SchedulerUnreachable,
    Task,
    TaskFailed,
    default_workers,
    run_tasks,
    task_digest,
)
from docvo.testing.campaign_tasks import failing_task, kill_own_process, seeded_eigenvalues, thread_settings

#: Sleeps of the toy tasks: the slow first task finishes after later ones on two workers.
SLEEPS = (0.8, 0.05, 0.3, 0.05, 0.2, 0.05)
IN_PROCESS = Execution(workers=0, progress=False)


def eigen_tasks(sleeps=SLEEPS, log=None):
    """One toy task a sleep, keys ``seed0``...; the digest holds what the result depends on (not the
    sleep or the log)."""
    return [Task(f"seed{i}", seeded_eigenvalues, (i, 64, s, log), task_digest("eigen", i, 64))
            for i, s in enumerate(sleeps)]


def logged_seeds(log):
    """The seeds the toy tasks appended to ``log``, in order of completion."""
    return [int(line) for line in log.read_text().split()] if log.exists() else []


def pickled(results):
    """Each result's pickle (compared one by one: objects that results share, such as numpy's dtype
    singletons, are memoised differently in a pickle of the whole list)."""
    return [pickle.dumps(r) for r in results]


_BEFORE: set[int] = set()


@pytest.fixture(autouse=True)
def processes_before():
    """The child processes that exist before each test (other tests of the same session may leave
    helpers such as multiprocessing's resource tracker): only processes started since count."""
    _BEFORE.clear()
    _BEFORE.update(p.pid for p in psutil.Process().children(recursive=True))


def worker_processes():
    """Child processes of this one started during the test, but for multiprocessing's resource
    tracker (which lives as long as the interpreter once any process has been spawned)."""
    children = psutil.Process().children(recursive=True)
    return [p for p in children if p.pid not in _BEFORE and "multiprocessing.resource_tracker" not in " ".join(p.cmdline())]


def test_results_and_stored_bytes_identical_in_process_and_on_2_workers_in_any_completion_order(tmp_path):
    """In-process and on 2 workers the results have byte-equal pickles and the store byte-equal
    files, although on 2 workers the tasks complete out of order; no worker process outlives a run.
    (One worker is the same code path as two, in order: not run, one cluster start fewer.)"""
    log = tmp_path / "completed.txt"
    runs = {}
    for workers in (0, 2):
        store = tmp_path / f"cells-{workers}"
        tasks = eigen_tasks(log=str(log) if workers == 2 else None)
        results = run_tasks(tasks, store, Execution(workers=workers, progress=False))
        assert worker_processes() == []
        runs[workers] = (pickled(results), {p.name: p.read_bytes() for p in sorted(store.iterdir())})
    completion = logged_seeds(log)
    assert sorted(completion) == list(range(len(SLEEPS))) and completion != sorted(completion)
    assert len(runs[0][1]) == len(SLEEPS)
    assert runs[0] == runs[2]


def test_worker_killed_mid_task_is_retried_and_results_unchanged(tmp_path, monkeypatch):
    """With the fault injection on, one worker SIGKILLs itself in its first task (in-process runs
    ignore it); the campaign still completes, every cell is stored, and the results equal the
    undisturbed ones."""
    marker = tmp_path / "killed-worker.pid"
    monkeypatch.setenv(KILL_WORKER_ONCE_VARIABLE, str(marker))
    expected = pickled(run_tasks(eigen_tasks(), None, IN_PROCESS))
    assert not marker.exists()
    results = run_tasks(eigen_tasks(), tmp_path / "cells", Execution(workers=2, progress=False))
    killed = int(marker.read_text())
    assert not psutil.pid_exists(killed)
    assert pickled(results) == expected
    assert CellStore(tmp_path / "cells").keys() == sorted(t.key for t in eigen_tasks())
    assert worker_processes() == []


def test_task_that_kills_every_worker_fails_naming_its_key(tmp_path):
    """A task that crashes each worker it runs on ends, after Dask's allowed retries, in TaskFailed
    naming the key (from Dask's KilledWorker); the cluster's processes are gone afterwards."""
    import distributed  # noqa: F401  # its config defaults must exist before dask.config.set: a set that
    # inserts the 'distributed' key deletes the whole section on exit, defaults loaded meanwhile included

    crasher = [Task("crasher", kill_own_process, (), "d")]
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):  # two deaths instead of four: faster
        with pytest.raises(TaskFailed, match=r"task 'crasher' failed: every Dask worker that ran it died \(2 tries"
                           ) as info:
            run_tasks(crasher, tmp_path, Execution(workers=1, progress=False))
    assert info.value.key == "crasher"
    assert type(info.value.__cause__).__name__ == "KilledWorker"
    assert worker_processes() == []


def test_existing_cluster_by_address_gives_the_same_results_and_names_failures(tmp_path):
    """``scheduler=ADDRESS`` runs on a cluster the caller started: the same results as in-process, a
    raising task named with its original exception, and the cluster left running."""
    from distributed import Client, LocalCluster

    tasks = eigen_tasks(SLEEPS[:3])
    expected = pickled(run_tasks(tasks, None, IN_PROCESS))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        on_cluster = Execution(scheduler=cluster.scheduler_address, progress=False)
        assert pickled(run_tasks(tasks, tmp_path, on_cluster)) == expected
        with pytest.raises(TaskFailed, match=r"task 'bug' failed: ValueError: wrong sign") as info:
            run_tasks([Task("bug", failing_task, ("wrong sign",), "d")], tmp_path, on_cluster)
        assert isinstance(info.value.__cause__, ValueError)
        with Client(cluster, set_as_default=False) as client:
            assert len(client.scheduler_info()["workers"]) == 1
    assert CellStore(tmp_path).keys() == ["seed0", "seed1", "seed2"]


def test_failing_task_names_its_key_and_finished_tasks_stay_stored(tmp_path):
    """In-process, the tasks before a raising one are stored; the error names the key and the
    original exception, which is its cause."""
    ok = eigen_tasks((0.0, 0.0, 0.0))
    tasks = [ok[0], ok[1], Task("bug", failing_task, ("wrong sign",), "d"), ok[2]]
    with pytest.raises(TaskFailed, match=r"task 'bug' failed: ValueError: wrong sign") as info:
        run_tasks(tasks, tmp_path, IN_PROCESS)
    assert isinstance(info.value.__cause__, ValueError)
    assert CellStore(tmp_path).keys() == ["seed0", "seed1"]


def test_rerun_computes_only_missing_changed_or_damaged_cells(tmp_path, capsys):
    """A run of half the tasks, then of all, computes each task once and says how many it reused; a
    damaged store file and a changed digest are recomputed, the rest loaded."""
    log, store = tmp_path / "calls.txt", tmp_path / "cells"
    tasks = eigen_tasks((0.0,) * 6, log=str(log))
    run_tasks(tasks[:3], store, IN_PROCESS)
    full = run_tasks(tasks, store, IN_PROCESS)
    assert logged_seeds(log) == [0, 1, 2, 3, 4, 5]
    assert "cells: 3 of 6 reused" in capsys.readouterr().err
    CellStore(store).file("seed1").write_bytes(b"half a pickle")
    tasks[4] = dataclasses.replace(tasks[4], digest=task_digest("eigen", 4, 64, "new code"))
    again = run_tasks(tasks, store, IN_PROCESS)
    assert logged_seeds(log) == [0, 1, 2, 3, 4, 5, 1, 4]
    assert pickled(again) == pickled(full)
    assert CellStore(store).load("seed4", tasks[4].digest)["seed"] == 4


def test_tasks_run_with_one_thread_in_process_and_on_workers(monkeypatch):
    """In-process a task sees one torch and numba thread and the caller's counts come back after; a
    local worker sees one thread and the four thread variables at 1 although the caller's are 2, and
    the caller's environment is unchanged afterwards."""
    import numba
    import torch

    task = [Task("threads", thread_settings, (), "d")]
    torch_before, numba_before = torch.get_num_threads(), numba.get_num_threads()
    numba_caller = min(2, numba.config.NUMBA_NUM_THREADS)
    try:
        torch.set_num_threads(2)
        numba.set_num_threads(numba_caller)
        [here] = run_tasks(task, None, IN_PROCESS)
        assert (here["torch"], here["numba"]) == (1, 1)
        assert (torch.get_num_threads(), numba.get_num_threads()) == (2, numba_caller)
    finally:
        torch.set_num_threads(torch_before)
        numba.set_num_threads(numba_before)
    for variable in THREAD_VARIABLES:
        monkeypatch.setenv(variable, "2")
    [there] = run_tasks(task, None, Execution(workers=1, progress=False))
    assert there == {"torch": 1, "numba": 1, "environment": {v: "1" for v in THREAD_VARIABLES}}
    assert {v: os.environ[v] for v in THREAD_VARIABLES} == {v: "2" for v in THREAD_VARIABLES}


def test_unreachable_scheduler_is_one_clear_line(tmp_path):
    """An address where no scheduler listens gives SchedulerUnreachable (an OSError), one line that
    names the address and says how to start one; a malformed address is a ValueError."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    with pytest.raises(SchedulerUnreachable) as info:
        run_tasks(eigen_tasks((0.0,)), tmp_path, Execution(scheduler=address, connect_timeout_s=1.0, progress=False))
    message = str(info.value)
    assert isinstance(info.value, OSError)
    assert message.startswith(f"cannot reach the Dask scheduler at {address}: ") and "\n" not in message
    assert "start one with `dask scheduler`" in message and "leave out --scheduler" in message
    with pytest.raises(ValueError, match="scheduler='no-port-here' is not a Dask scheduler address"):
        run_tasks(eigen_tasks((0.0,)), tmp_path, Execution(scheduler="no-port-here", progress=False))


def test_progress_bar_counts_every_task_including_reused_ones(tmp_path, capsys, monkeypatch):
    """The bar (on stderr, labelled by ``desc``) reaches the number of tasks, reused ones included;
    ``progress=False`` prints no bar.  (Bars are drawn only on a terminal: the captured stderr
    claims to be one.)"""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    tasks = eigen_tasks((0.0,) * 3)
    run_tasks(tasks[:2], tmp_path, IN_PROCESS, desc="toy cells")
    assert capsys.readouterr().err == ""
    run_tasks(tasks, tmp_path, Execution(workers=0, progress=True), desc="toy cells")
    err = capsys.readouterr().err
    assert "toy cells: 2 of 3 reused" in err
    assert "toy cells: 100%" in err and "3/3" in err


def test_task_digest_is_stable_across_processes_and_sensitive_to_values():
    """The digest of settings is the same in a fresh process (other hash seed), ignores a dict's key
    order, and changes with any field; a value without a stable form is a TypeError."""
    parts = ("basin", DOCConfig(), {"b": 1, "a": [1.5, None]}, 3)
    code = ("from docvo.correction.config import DOCConfig; from docvo.study.execution import task_digest; "
            "print(task_digest('basin', DOCConfig(), {'b': 1, 'a': [1.5, None]}, 3))")
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                           env={**os.environ, "PYTHONHASHSEED": "12345"}).stdout.strip()
    assert other == task_digest(*parts)
    assert task_digest("basin", DOCConfig(), {"a": [1.5, None], "b": 1}, 3) == other
    assert task_digest("basin", DOCConfig(lr=1e-3), {"b": 1, "a": [1.5, None]}, 3) != other
    assert task_digest("basin", DOCConfig(), {"b": 1, "a": [1.5, None]}, 4) != other
    with pytest.raises(TypeError, match="cannot hash a object"):
        task_digest(object())


def test_bad_tasks_and_settings_are_refused():
    """Duplicate keys, a key that cannot name a file, a lambda, a negative worker count and an empty
    scheduler address are ValueErrors naming what is wrong; the default is the usable cores."""
    ok = eigen_tasks((0.0,))[0]
    with pytest.raises(ValueError, match="duplicate task key 'seed0'"):
        run_tasks([ok, ok], None, IN_PROCESS)
    with pytest.raises(ValueError, match="bad cell key 'a/b'"):
        Task("a/b", seeded_eigenvalues, (0,), "d")
    with pytest.raises(ValueError, match="module-level function"):
        Task("k", lambda: 0, (), "d")
    with pytest.raises(ValueError, match="args must be a tuple"):
        Task("k", seeded_eigenvalues, [0], "d")
    with pytest.raises(ValueError, match="workers must be an integer >= 0"):
        Execution(workers=-1)
    with pytest.raises(ValueError, match="scheduler must be"):
        Execution(scheduler="")
    assert Execution().workers == default_workers() == len(os.sched_getaffinity(0))
