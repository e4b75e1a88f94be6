"""Deterministic toy tasks for the tests of :mod:`docvo.study.execution`.

They are module-level functions of an installed package, so a Dask worker imports them by
reference, as it does the real cells.  Nothing here imports torch or numba except
:func:`thread_settings`, which reports the thread settings a task runs under.
"""

from __future__ import annotations

import os
import signal
import time
from typing import Any

import numpy as np

from docvo.threads import THREAD_VARIABLES


def seeded_eigenvalues(seed: int, size: int = 64, sleep_s: float = 0.0, log: str | None = None) -> dict[str, Any]:
    """A result that depends only on ``seed``: a seeded ``size x size`` matrix ``A`` and the
    eigenvalues of ``A A^T`` (a BLAS product and a LAPACK solve).  Sleeps ``sleep_s`` first, so that
    tasks finish in an order the caller chooses, and appends ``seed`` to the file ``log`` when done
    (the log's lines are the order of completion, and count the calls).

    Returns ``{"seed": int, "eigenvalues": (3,) float64 array (the largest), "trace": float,
    "corner": (2, 2) float64 array}``.
    """
    time.sleep(sleep_s)
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((size, size))
    gram = a @ a.T
    result = {"seed": seed, "eigenvalues": np.linalg.eigvalsh(gram)[-3:], "trace": float(np.trace(gram)),
              "corner": gram[:2, :2].copy()}
    if log is not None:
        with open(log, "a", encoding="utf-8") as f:  # one short O_APPEND write: whole lines from every process
            f.write(f"{seed}\n")
    return result


def failing_task(message: str) -> None:
    """Raise ``ValueError(message)``: a cell with a bug."""
    raise ValueError(message)


def kill_own_process() -> None:
    """SIGKILL the Dask worker process that runs it (a cell that crashes its worker every time, as a
    segfault or the out-of-memory killer would).  Outside a Dask worker it raises ``RuntimeError``
    instead: it never kills the caller."""
    from distributed import get_worker

    try:
        get_worker()
    except ValueError:
        raise RuntimeError("kill_own_process runs only on a Dask worker") from None
    os.kill(os.getpid(), signal.SIGKILL)


def thread_settings() -> dict[str, Any]:
    """The thread settings the task runs under: ``{"torch": int, "numba": int, "environment":
    {variable: value or None}}`` for the variables of :data:`THREAD_VARIABLES`."""
    import numba
    import torch

    return {"torch": torch.get_num_threads(), "numba": numba.get_num_threads(),
            "environment": {v: os.environ.get(v) for v in THREAD_VARIABLES}}
