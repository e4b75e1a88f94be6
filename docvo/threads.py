"""The thread pools docvo computes with, bounded together.

Three runtimes keep their own pools: torch's intra-op pool, numba's parallel kernels (the fused
energy and normal equations: the hot path), and the BLAS / OpenMP libraries that numpy, scipy and
torch load.  Bounding one leaves the others free: ``torch.set_num_threads(1)`` alone let numba take
every core, and on a shared 2-core machine ``docvo run --threads 1`` then ran about 9x slower than
with numba bounded too.  Environment variables (``OMP_NUM_THREADS``, ``NUMBA_NUM_THREADS``) act
only when a library loads, so they cannot bound a library already imported; this module bounds all
three at run time (BLAS and OpenMP through threadpoolctl).

    >>> from docvo.threads import limit_threads
    >>> limit_threads(1)          # this process, from now on
    >>> with threads_limited(1):  # a block, the previous counts restored after
    ...     ...
"""

from __future__ import annotations

import importlib
import importlib.util
from contextlib import contextmanager
from typing import Any, Iterator

#: The environment variables that size OpenMP's, MKL's, OpenBLAS's and numba's pools when each loads:
#: set in a child's environment before it imports numpy (the study's Dask workers, the test tasks).
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")


def _loaded(name: str) -> Any:
    """The module ``name`` if it is installed (imported here), else None."""
    return importlib.import_module(name) if importlib.util.find_spec(name) is not None else None


def _check(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"threads must be an integer >= 1, got {n!r}")
    return n


def thread_counts() -> dict[str, int]:
    """The threads each pool may use now: ``torch``, ``numba`` and ``blas`` (the largest of the
    loaded BLAS / OpenMP libraries; 0 if none is loaded)."""
    from threadpoolctl import threadpool_info

    torch, numba = _loaded("torch"), _loaded("numba")
    return {
        "torch": torch.get_num_threads() if torch is not None else 0,
        "numba": numba.get_num_threads() if numba is not None else 0,
        "blas": max((lib["num_threads"] for lib in threadpool_info()), default=0),
    }


def _set_torch_and_numba(n: int) -> None:
    torch, numba = _loaded("torch"), _loaded("numba")
    if torch is not None:
        torch.set_num_threads(n)
    if numba is not None:
        numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def limit_threads(n: int) -> None:
    """Bound torch, numba and every loaded BLAS / OpenMP pool of this process to ``n`` threads
    (numba to at most the threads it was started with, ``NUMBA_NUM_THREADS``)."""
    from threadpoolctl import threadpool_limits

    _set_torch_and_numba(_check(n))
    threadpool_limits(limits=n)


@contextmanager
def threads_limited(n: int) -> Iterator[None]:
    """:func:`limit_threads` for the block; torch's, numba's and the BLAS pools' counts are restored
    after."""
    from threadpoolctl import threadpool_limits

    _check(n)
    before = thread_counts()
    try:
        _set_torch_and_numba(n)
        with threadpool_limits(limits=n):
            yield
    finally:
        torch, numba = _loaded("torch"), _loaded("numba")
        if torch is not None:
            torch.set_num_threads(before["torch"])
        if numba is not None:
            numba.set_num_threads(before["numba"])
