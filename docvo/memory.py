"""Work that cannot fit this machine, refused before it starts.

A command given an absurd size (``--working-size 100000x100000``, ``--trials 1000000000``,
``--batch-size 100000``) used to run until an allocation failed deep inside torch or numpy, with a
traceback, or to page the machine to a halt.  The entry points estimate a **lower bound** of the
memory the work needs from a few bytes per pixel that it certainly allocates, and refuse with
:class:`MemoryNeedError` (a ``ValueError``: the command line prints one line) when even that bound
exceeds the memory available now.  Being a lower bound, the check never refuses work that would fit.

    >>> check_memory("working_size=100000x100000", 100_000 * 100_000 * BYTES_PER_PIXEL_CORRECTION)
    Traceback (most recent call last):
    MemoryNeedError: working_size=100000x100000 needs at least 800 GB of memory; ...
"""

from __future__ import annotations

import os

#: Bytes a pixel certainly costs per hypothesis in the correction: the forward and backward warps'
#: sampling grids, warped images, residuals and masks (about 20 float32 values).
BYTES_PER_PIXEL_CORRECTION = 80
#: Bytes a pixel certainly costs per sample in training: three RGB frames and their depth and
#: explainability maps in float32, before any network activation.
BYTES_PER_PIXEL_TRAINING = 48
#: Bytes a perturbation costs in a study: its pose vector and its errors at every iterate (float64).
BYTES_PER_TRIAL = 400


class MemoryNeedError(ValueError):
    """The work needs more memory than this machine has available; the message names the setting."""


def available_memory() -> int:
    """Bytes of memory available now (psutil where installed, else the free physical pages)."""
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except ImportError:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def format_bytes(n: float) -> str:
    """``1234567`` -> ``1.2 MB`` (decimal units)."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    raise AssertionError  # unreachable


def check_memory(setting: str, needed_bytes: float) -> None:
    """Raise :class:`MemoryNeedError` naming ``setting`` (``"working_size=832x256"``) when
    ``needed_bytes`` (a lower bound) exceeds the memory available now."""
    available = available_memory()
    if needed_bytes > available:
        raise MemoryNeedError(f"{setting} needs at least {format_bytes(needed_bytes)} of memory; this machine has "
                              f"{format_bytes(available)} available: choose a smaller value")
