"""Run the independent tasks of a campaign (its cells) on Dask distributed: stored, resumable, and
with results that do not depend on how many workers ran them or in which order they finished.

:func:`run_tasks` takes :class:`Task` s (a key, an importable function, its small arguments and a
digest of everything that determines the result) and returns their results in the order of the
tasks.  With a store directory (:class:`docvo.study.cell_store.CellStore`) a task already stored
with the same digest is loaded instead of computed, and each computed result is written atomically
as soon as it arrives, so an interrupted campaign rerun in the same directory computes only what
is missing.

How Dask is used (:class:`Execution`):

- ``workers=N`` (the default: the usable cores) starts a ``distributed.LocalCluster`` of N worker
  processes with one thread each for the length of the call; ``scheduler="tcp://host:8786"``
  connects to an existing cluster instead (its workers need docvo installed, at the same version;
  ``dask worker ADDRESS --nworkers N --nthreads 1`` gives one task a process, as locally);
  ``workers=0`` runs every task in this process, without Dask.
- What is shipped to a worker is the function *by reference* (its module and name; the worker
  imports it) and the pickled arguments: a few hundred bytes a task.  The task runs on the worker,
  its result is pickled back to this process (the client), stored here and put at the task's
  index; the output is merged in task order, never in order of completion.
- A worker process that dies while running a task (a crash in native code, the out-of-memory
  killer, a kill) is restarted by its nanny and the scheduler runs the task again elsewhere; only a
  task that has killed ``distributed.scheduler.allowed-failures`` + 1 workers (Dask's default 3,
  and at least 1 here so that one death is always retried) fails, with :class:`TaskFailed` naming it.
- One thread a task for torch, numba and BLAS, so that no result depends on the mode: the local
  workers get ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``, ``OPENBLAS_NUM_THREADS`` and
  ``NUMBA_NUM_THREADS`` = 1 in their environment before they start (BLAS reads them when numpy is
  imported, which a worker does before any task arrives), and in every mode the task wrapper sets
  ``torch.set_num_threads(1)``, ``numba.set_num_threads(1)`` and, with threadpoolctl, one thread
  for every BLAS and OpenMP pool already loaded (for ``workers=0`` the caller's counts are restored
  afterwards), so an existing cluster's workers are bounded too.
- Local workers are spawned processes: a script that calls :func:`run_tasks` with ``workers >= 1``
  needs the usual ``if __name__ == "__main__":`` guard.

Fault injection for tests: with ``DOCVO_KILL_WORKER_ONCE=<path>`` in the environment of the workers
(set it before the cluster starts), the first task to start on a Dask worker creates ``<path>``
(``O_EXCL``: exactly one task wins) and SIGKILLs its own worker process; later tasks, and the
retry, run normally.  It is never acted on in this process (``workers=0``).
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import logging
import math
import os
import pickle
import re
import signal
import sys
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from docvo.study.cell_store import MISSING, CellStore, validate_key
from docvo.threads import THREAD_VARIABLES, limit_threads, threads_limited

#: The environment variable of the fault injection described in the module docstring.
KILL_WORKER_ONCE_VARIABLE = "DOCVO_KILL_WORKER_ONCE"

#: How long :func:`run_tasks` tries to reach an existing scheduler, and then waits for its handshake,
#: before giving up (seconds).
SCHEDULER_TIMEOUT_S = 5.0


def default_workers() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # no sched_getaffinity (macOS, Windows)
        return max(1, os.cpu_count() or 1)


class SchedulerUnreachable(OSError):
    """The Dask scheduler at the given address did not answer in time."""


class TaskFailed(RuntimeError):
    """A task raised, or killed every worker that ran it; ``key`` names it and ``__cause__`` is the
    original exception (the task's own, or Dask's ``KilledWorker``)."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class Execution:
    """Where the tasks run: ``workers`` local worker processes with one thread each (0: in this
    process, without Dask), or the existing Dask cluster at ``scheduler`` (then ``workers`` is not
    used); ``progress``: a progress bar over the tasks on stderr; ``connect_timeout_s``: how long to
    try to reach ``scheduler``, and then to wait for its answer."""

    workers: int = field(default_factory=default_workers)
    scheduler: str | None = None
    progress: bool = True
    connect_timeout_s: float = SCHEDULER_TIMEOUT_S

    def __post_init__(self) -> None:
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 0:
            raise ValueError(f"workers must be an integer >= 0 (0: run in this process), got {self.workers!r}")
        if self.scheduler is not None and (not isinstance(self.scheduler, str) or not self.scheduler.strip()):
            raise ValueError("scheduler must be a Dask scheduler address such as tcp://host:8786 or None, "
                             f"got {self.scheduler!r}")
        if self.scheduler is not None:  # refused here, before a campaign touches its output folder
            _check_address(self.scheduler)
        if not isinstance(self.progress, bool):
            raise ValueError(f"progress must be True or False, got {self.progress!r}")
        if not (isinstance(self.connect_timeout_s, (int, float)) and self.connect_timeout_s > 0):
            raise ValueError(f"connect_timeout_s must be a positive number of seconds, got {self.connect_timeout_s!r}")


@dataclass(frozen=True)
class Task:
    """One cell: ``function(*args)`` gives its result.  ``key``: unique and file-name safe
    (``street-seed3``); ``function``: a module-level function (workers import it by name);
    ``args``: small picklable values; ``digest``: :func:`task_digest` of everything that determines
    the result (stored beside it: a stored result with another digest is recomputed);
    ``provenance``: those inputs in plain values, stored beside the result (None: not recorded)."""

    key: str
    function: Callable[..., Any]
    args: tuple[Any, ...]
    digest: str
    provenance: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        validate_key(self.key)
        qualname = getattr(self.function, "__qualname__", "")
        if not callable(self.function) or not qualname or "<" in qualname:
            raise ValueError(f"task {self.key!r}: function must be a module-level function "
                             f"(workers import it by name), got {self.function!r}")
        if not isinstance(self.args, tuple):
            raise ValueError(f"task {self.key!r}: args must be a tuple, got {type(self.args).__name__}")
        if not isinstance(self.digest, str) or not self.digest:
            raise ValueError(f"task {self.key!r}: digest must be a non-empty string, got {self.digest!r}")


def _canonical(x: Any) -> Any:
    """``x`` as plain JSON values that are equal exactly when the inputs are: dataclasses and enums
    tagged with their type, dicts as sorted pairs, arrays with dtype and shape."""
    if x is None or isinstance(x, (bool, int, str)):
        return x
    if isinstance(x, float):
        return x if math.isfinite(x) else repr(x)
    if isinstance(x, enum.Enum):
        return {"enum": f"{type(x).__module__}.{type(x).__qualname__}", "name": x.name}
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {"dataclass": f"{type(x).__module__}.{type(x).__qualname__}",
                "fields": {f.name: _canonical(getattr(x, f.name)) for f in dataclasses.fields(x)}}
    if isinstance(x, dict):
        pairs = [[_canonical(k), _canonical(v)] for k, v in x.items()]
        return {"dict": sorted(pairs, key=lambda kv: json.dumps(kv[0], sort_keys=True))}
    if isinstance(x, (list, tuple)):
        return [_canonical(v) for v in x]
    if isinstance(x, (set, frozenset)):
        return {"set": sorted((_canonical(v) for v in x), key=lambda v: json.dumps(v, sort_keys=True))}
    if isinstance(x, os.PathLike):
        return {"path": os.fspath(x)}
    if isinstance(x, bytes):
        return {"bytes": x.hex()}
    if hasattr(x, "dtype") and hasattr(x, "shape") and hasattr(x, "tolist"):  # numpy arrays and scalars
        return {"array": str(x.dtype), "shape": list(x.shape), "data": _canonical(x.tolist())}
    if callable(x) and hasattr(x, "__module__") and hasattr(x, "__qualname__"):  # functions, classes
        return {"callable": f"{x.__module__}.{x.__qualname__}"}
    raise TypeError(f"task_digest cannot hash a {type(x).__name__} stably; "
                    "pass plain values, dataclasses, enums, arrays, paths or functions")


def task_digest(*parts: Any) -> str:
    """The first 16 hex digits of the SHA-256 of a canonical JSON form of ``parts``: the same in every
    process and run; changes when any value changes (a float, a field of a settings dataclass, a
    dict entry; not the order of a dict's keys).  ``TypeError`` for a value without a stable form."""
    text = json.dumps(_canonical(list(parts)), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _kill_worker_once() -> None:
    """The fault injection of the module docstring: the first caller SIGKILLs its process."""
    marker = os.environ.get(KILL_WORKER_ONCE_VARIABLE)
    if not marker:
        return
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:  # another task got there first: run normally
        return
    os.write(fd, f"{os.getpid()}\n".encode())
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)


def _run_task(function: Callable[..., Any], args: tuple[Any, ...], on_worker: bool) -> Any:
    """What a worker (or this process, for ``workers=0``) runs for one task."""
    if on_worker:
        _kill_worker_once()
    if on_worker:
        # a worker keeps one thread: restoring would race with a task in another of its threads
        limit_threads(1)
        return function(*args)
    with threads_limited(1):
        return function(*args)


def _failure(key: str, exc: BaseException) -> TaskFailed:
    """The error :func:`run_tasks` raises (from ``exc``) when the task ``key`` failed with ``exc``."""
    killed = "distributed" in sys.modules and isinstance(exc, sys.modules["distributed"].KilledWorker)
    if killed:
        tries = getattr(exc, "allowed_failures", -1) + 1
        return TaskFailed(key, f"task {key!r} failed: every Dask worker that ran it died ({tries} tries; a crash in "
                               "native code, out of memory or a kill; distributed.scheduler.allowed-failures sets "
                               "the retries); the workers' logs may say why")
    return TaskFailed(key, f"task {key!r} failed: {type(exc).__name__}: {exc}")


@contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """``os.environ`` updated with ``values`` for the block (child processes started in it inherit
    them); the previous values, or their absence, restored after."""
    before = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in before.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextmanager
def _dask_client(execution: Execution, n_tasks: int) -> Iterator[Any]:
    """A ``distributed.Client`` of the existing cluster at ``execution.scheduler``, or of a local
    cluster of ``min(workers, n_tasks)`` one-thread worker processes; closed (and the local cluster
    with its processes shut down) when the block ends, however it ends."""
    import dask
    from distributed import Client, LocalCluster

    if execution.scheduler is not None:
        client = _connect(execution.scheduler, execution.connect_timeout_s)
        try:
            if not client.scheduler_info().get("workers"):
                print(f"no Dask worker is connected to {execution.scheduler} yet; waiting "
                      f"(start some with `dask worker {execution.scheduler}`)", file=sys.stderr)
            yield client
        finally:
            _close(client, "client")
        return
    allowed = max(1, int(dask.config.get("distributed.scheduler.allowed-failures")))
    # The workers inherit this process's environment when they are spawned (and again when a nanny
    # restarts one), before they import numpy: so the variables are set here for the cluster's life.
    with _environment({v: "1" for v in THREAD_VARIABLES}), \
            dask.config.set({"distributed.scheduler.allowed-failures": allowed}):
        cluster = LocalCluster(n_workers=min(execution.workers, n_tasks), threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
        try:
            client = Client(cluster, set_as_default=False)
            try:
                yield client
            finally:
                _close(client, "client")
        finally:
            _close(cluster, "local cluster")


def _close(thing: Any, what: str) -> None:
    """Close a Dask client or local cluster; a shutdown that times out (a loaded machine) is reported
    and ignored: every result is already stored, and the worker processes end with this one."""
    try:
        thing.close()
    except TimeoutError:
        print(f"docvo: closing the Dask {what} timed out (the results are complete and stored)", file=sys.stderr)


#: Schemes whose addresses are ``HOST:PORT`` (Dask's others: ``inproc``, ``ucx``).
_HOST_PORT_SCHEMES = ("tcp", "tls", "ws", "wss")


#: What to check when the server at a scheduler address is not a Dask scheduler.
_CHECK_ADDRESS = ("check the address (the scheduler's own port, 8786 by default, not an HTTP port such as its dashboard's 8787) "
                  "or leave out --scheduler")


def _connect(address: str, timeout_s: float) -> Any:
    """A client of the scheduler at ``address``: ``ValueError`` naming a malformed address,
    :class:`SchedulerUnreachable` (one line) when no Dask scheduler answers there in time."""
    from distributed import Client

    if _check_address(address) in _HOST_PORT_SCHEMES:  # an in-process (inproc) one cannot be a foreign server
        _handshake(address, timeout_s)
    try:
        return Client(address, timeout=timeout_s, set_as_default=False)
    except OSError as exc:  # includes TimeoutError
        raise _unreachable(address, exc) from None


def _check_address(address: str) -> str:
    """The scheme of ``address``; ``ValueError`` unless it is a scheduler address Dask can dial (a
    known scheme and, for the network ones, a port in 1..65535), checked before a ``Client`` exists:
    one made for a bad address fails in its constructor and then again, with a traceback and a
    wait, when it is garbage-collected."""
    from distributed.comm.addressing import get_address_host_port, parse_address
    from distributed.comm.registry import get_backend

    try:
        scheme, _ = parse_address(address)
        get_backend(scheme)
        port = get_address_host_port(address)[1] if scheme in _HOST_PORT_SCHEMES else 1
        if not 0 < port < 65536:
            raise ValueError(f"port {port} is not in 1..65535")
    except ValueError as exc:
        raise ValueError(f"scheduler={address!r} is not a Dask scheduler address ({exc}); "
                         "give the one `dask scheduler` prints, e.g. tcp://host:8786") from None
    return scheme


def _handshake(address: str, timeout_s: float) -> None:
    """Open one connection to ``address`` and exchange Dask's handshake, then close it; raises
    :class:`SchedulerUnreachable` when that fails or takes longer than ``timeout_s`` to connect and
    ``timeout_s`` more to answer.  Dask's own connect timeout covers the connection only, and its
    handshake read has none: a ``Client`` of a server that accepts and never answers (a stuck
    process, an HTTP server) waits for as long as TCP lets it.  Run on an event loop of its own in a
    thread of its own, so that it works where the caller runs a loop (a notebook)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from distributed.comm import CommClosedError, connect

    async def exchange() -> None:
        comm = await connect(address, timeout=timeout_s)
        await comm.close()

    def run() -> None:
        asyncio.run(asyncio.wait_for(exchange(), 2 * timeout_s))

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="docvo-scheduler-handshake") as pool:
        try:
            pool.submit(run).result()
        except TimeoutError:  # the connection was made (Dask's connect gives up after timeout_s), no answer
            raise SchedulerUnreachable(
                f"the server at {address} accepted a connection but did not answer Dask's handshake in "
                f"{2 * timeout_s:g} s: it is not a Dask scheduler, or it is stuck; {_CHECK_ADDRESS}") from None
        except CommClosedError as exc:
            raise SchedulerUnreachable(
                f"the server at {address} closed the connection during Dask's handshake ({_reason(exc)}): it is "
                f"not a Dask scheduler, or one of another protocol version; {_CHECK_ADDRESS}") from None
        except OSError as exc:  # Dask's connect: refused, unresolvable, unroutable, timed out
            raise _unreachable(address, exc) from None
        except Exception as exc:  # what a server that is not Dask's sends decodes to anything (MemoryError, ...)
            raise SchedulerUnreachable(
                f"the server at {address} answered, but not in Dask's protocol (reading its answer raised "
                f"{type(exc).__name__}): it is not a Dask scheduler; {_CHECK_ADDRESS}") from None


def _reason(exc: BaseException) -> str:
    """``exc``'s message on one line (its type's name when it has none), without the connector
    object Dask's messages start with (``in <distributed.comm.tcp.TCPConnector object at 0x...>: ``)."""
    return re.sub(r"^in <[^>]*>: ", "", " ".join(str(exc).split())) or type(exc).__name__


def _unreachable(address: str, exc: OSError) -> SchedulerUnreachable:
    """The error for a scheduler that ``exc`` says cannot be reached (with the last try's own reason:
    Dask's "timed out" hides a refused connection or an unknown host)."""
    cause = f" ({_reason(exc.__cause__)})" if exc.__cause__ is not None else ""
    return SchedulerUnreachable(
        f"cannot reach the Dask scheduler at {address}: {_reason(exc)}{cause}; start one with `dask scheduler` "
        f"(and workers with `dask worker ADDRESS`) or leave out --scheduler")


def _run_on_dask(tasks: Sequence[Task], todo: list[int], execution: Execution,
                 finished: Callable[[int, Any], None]) -> None:
    """Submit the tasks of ``todo`` (indices into ``tasks``) and hand each result to ``finished`` as it
    arrives; the first failure cancels the rest and raises :class:`TaskFailed`."""
    from distributed import as_completed

    run = uuid.uuid4().hex[:8]  # Dask keys are global on a shared scheduler: never reuse another run's
    with _dask_client(execution, len(todo)) as client:
        futures = {client.submit(_run_task, tasks[i].function, tasks[i].args, True,
                                 key=f"{tasks[i].key}-{run}", pure=False): i for i in todo}
        try:
            for future in as_completed(futures, loop=client.loop):
                i = futures[future]
                try:
                    result = future.result()
                except Exception as exc:
                    raise _failure(tasks[i].key, exc) from exc
                future.release()  # the worker may forget it now
                finished(i, result)
        finally:
            client.cancel([f for f in futures if not f.done()])


def run_tasks(tasks: Sequence[Task], store: str | Path | None, execution: Execution = Execution(),
              desc: str = "cells") -> list[Any]:
    """The results of ``tasks``, in the order of ``tasks`` (never the order of completion).

    With a ``store`` directory: a task whose key is stored with the same digest is loaded, not
    recomputed (stderr says how many); every computed result is written to the store atomically as
    soon as it arrives (an interrupted run keeps its finished tasks); a stored result with another
    digest, or an unreadable one, is recomputed and overwritten.  A result computed in this process
    is returned as a pickled copy, as one from a worker or the store is, so every mode returns the
    same objects (sharing nothing between results).  ``execution`` says where the tasks
    run (module docstring); ``desc`` labels the progress bar.  Raises ``ValueError`` for duplicate
    keys, :class:`TaskFailed` for a task that raised or killed its workers (the finished ones are
    stored), :class:`SchedulerUnreachable` when ``execution.scheduler`` does not answer.
    """
    from tqdm.auto import tqdm

    tasks = list(tasks)
    for task in tasks:
        if not isinstance(task, Task):
            raise ValueError(f"run_tasks takes Task objects, got {type(task).__name__}")
    seen: set[str] = set()
    for task in tasks:
        if task.key in seen:
            raise ValueError(f"duplicate task key {task.key!r}")
        seen.add(task.key)
    cells = CellStore(store) if store is not None else None
    results = [cells.load(t.key, t.digest) if cells is not None else MISSING for t in tasks]
    todo = [i for i, r in enumerate(results) if r is MISSING]
    reused = len(tasks) - len(todo)
    if reused:
        print(f"{desc}: {reused} of {len(tasks)} reused from {store}", file=sys.stderr)

    with tqdm(total=len(tasks), desc=desc, disable=None if execution.progress else True) as bar:
        bar.update(reused)

        def finished(i: int, result: Any) -> None:
            if cells is not None:
                cells.save(tasks[i].key, tasks[i].digest, result, tasks[i].provenance)
            results[i] = result
            bar.update(1)

        if not todo:
            pass
        elif execution.scheduler is None and execution.workers == 0:
            for i in todo:
                try:
                    result = _run_task(tasks[i].function, tasks[i].args, on_worker=False)
                    # A pickled copy, as a worker's result is: it shares no object with the others
                    result = pickle.loads(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
                except Exception as exc:
                    raise _failure(tasks[i].key, exc) from exc
                finished(i, result)
        else:
            _run_on_dask(tasks, todo, execution, finished)
    return results
