"""Atomic file writes: a temporary file in the target's directory, fsync, then ``os.replace``.

A reader never sees half a file and an interrupted write leaves the previous version in place;
:func:`prepare_output_dir` sweeps the temporaries a killed writer leaves behind.
The file gets the permissions a plain ``open`` would give it (``0o666`` less the umask), not
``mkstemp``'s ``0o600``.  ``sim.writer.atomic_write_bytes`` is the renderer's twin (``sim`` cannot
import ``docvo``): same mode, same fsync, pinned by ``tests/sim/test_sim_writer.py``.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, Iterator


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_file(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; on a clean exit it is flushed, fsynced,
    given the usual permissions (``0o666`` less the umask; ``mkstemp`` would leave ``0o600``) and
    renamed onto ``path``.  On any error it is removed and ``path`` keeps its previous content."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


#: A temporary file of ``atomic_file`` lives for the milliseconds of one write; one this old was left
#: by a process killed mid-write (SIGKILL, power loss), as nothing else makes these names.
STALE_TEMPORARY_S = 60.0


#: The names of :func:`atomic_file`'s temporaries (and ``sim.writer``'s): ``.NAME.XXXXXXXX.tmp``, the
#: eight characters ``tempfile.mkstemp``'s; a user's ``.notes.tmp`` is not one and is never swept.
TEMPORARY_NAME = re.compile(r"\..+\.[a-z0-9_]{8}\.tmp")


def prepare_output_dir(directory: str | os.PathLike[str], stale_after_s: float = STALE_TEMPORARY_S) -> Path:
    """Create ``directory`` (and parents) if needed and delete the temporaries of :func:`atomic_file`
    (:data:`TEMPORARY_NAME`) older than ``stale_after_s`` that a killed writer left in it.  Fresher
    ones may belong to a writer at work and are kept; other files, hidden or not, are never touched."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    now = time.time()
    for tmp in out.glob(".*.tmp"):
        if TEMPORARY_NAME.fullmatch(tmp.name) is None:
            continue
        try:
            if tmp.is_file() and now - tmp.stat().st_mtime > stale_after_s:
                tmp.unlink()
        except FileNotFoundError:  # its writer finished or another cleaner got there first
            pass
    return out


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; raises ``OSError`` naming the path on failure."""
    with atomic_file(path, "wb") as f:
        f.write(data)


def _json_default(x: Any) -> Any:
    """numpy scalars and arrays, tuples of them, paths: as plain JSON values."""
    if hasattr(x, "tolist"):
        return x.tolist()
    if isinstance(x, os.PathLike):
        return os.fspath(x)
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def write_json_atomic(path: str | os.PathLike[str], obj: Any) -> None:
    """``obj`` as indented JSON (numpy values converted; NaN and inf become ``null``)."""
    text = json.dumps(_sanitize(obj), indent=2, default=_json_default, allow_nan=False)
    write_bytes_atomic(path, (text + "\n").encode("utf-8"))


def _sanitize(obj: Any) -> Any:
    """Non-finite floats to None, recursively (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {str(k): _sanitize(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_sanitize(v) for v in obj]
    return obj
