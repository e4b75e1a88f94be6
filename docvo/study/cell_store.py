"""The results of a campaign's cells on disk: one pickle a key, written atomically, checked by digest.

A cell is stored as ``DIRECTORY/KEY.pkl`` holding ``{"key": KEY, "digest": DIGEST, "provenance":
PROVENANCE, "result": RESULT}`` (pickle protocol :data:`PICKLE_PROTOCOL`, fixed so that the bytes do
not depend on the Python version's default); ``PROVENANCE`` is what the digest hashes, in plain
values (:func:`docvo.study.campaign.cell_provenances`), or None.  Cells stored before provenance was
recorded hold ``{"key", "digest", "result"}`` and are read as cells with no provenance.  Each file is
written with :func:`docvo.data.atomic.write_bytes_atomic`, so a killed run leaves whole cells or
none, never half a file.  :meth:`CellStore.load` returns :data:`MISSING` for a cell that is absent,
unreadable, stored under another key or computed from other inputs (another digest); the caller
recomputes it.  :meth:`CellStore.read` returns whatever is stored under a key, with its digest and
provenance, for a caller that judges them itself (``docvo study --report-only``).

Pickle runs code when it loads: read only stores this code (or you) wrote.
"""

from __future__ import annotations

import pickle
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic

#: The pickle protocol of every stored cell (5: Python >= 3.8).
PICKLE_PROTOCOL = 5

#: A key is a file name: letters, digits and ``. _ + -``, not starting with a dot (hidden files,
#: ``.`` and ``..``).
KEY_PATTERN = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9._+-]*")

SUFFIX = ".pkl"

#: The fields of a stored cell, and those of one stored before provenance was recorded.
FIELDS = frozenset({"key", "digest", "provenance", "result"})
FIELDS_WITHOUT_PROVENANCE = frozenset({"key", "digest", "result"})


class _Missing:
    """The type of :data:`MISSING`."""

    def __repr__(self) -> str:
        return "MISSING"


#: What :meth:`CellStore.load` returns when there is no usable stored result.
MISSING: Any = _Missing()


@dataclass(frozen=True)
class StoredCell:
    """What is stored under ``key``: the digest of its inputs, their ``provenance`` (None when not
    recorded) and the ``result``."""

    key: str
    digest: str
    provenance: dict[str, Any] | None
    result: Any


def validate_key(key: str) -> str:
    """``key`` itself when it can name a file (:data:`KEY_PATTERN`); ``ValueError`` naming it otherwise."""
    if not isinstance(key, str) or KEY_PATTERN.fullmatch(key) is None:
        raise ValueError(f"bad cell key {key!r}: use letters, digits and . _ + - (not starting with a dot)")
    return key


class CellStore:
    """The directory ``path`` (created if needed; stale temporaries of a killed writer removed)."""

    def __init__(self, path: str | Path) -> None:
        self.path = prepare_output_dir(path)

    def file(self, key: str) -> Path:
        """Where the cell ``key`` is stored."""
        return self.path / f"{validate_key(key)}{SUFFIX}"

    def read(self, key: str) -> Any:
        """The :class:`StoredCell` under ``key``, whatever its digest, or :data:`MISSING` (no file, an
        unreadable or truncated one, or another key inside)."""
        try:
            cell = pickle.loads(self.file(key).read_bytes())
        except FileNotFoundError:
            return MISSING
        except Exception:  # a damaged pickle can raise almost anything (EOFError, UnpicklingError, ...)
            return MISSING
        if not isinstance(cell, dict) or cell.keys() not in (FIELDS, FIELDS_WITHOUT_PROVENANCE) or cell["key"] != key:
            return MISSING
        return StoredCell(key, cell["digest"], cell.get("provenance"), cell["result"])

    def load(self, key: str, digest: str) -> Any:
        """The stored result of ``key`` if it was computed from inputs with ``digest``, else :data:`MISSING`
        (no file, an unreadable or truncated one, another key or another digest inside)."""
        cell = self.read(key)
        if cell is MISSING or cell.digest != digest:
            return MISSING
        return cell.result

    def save(self, key: str, digest: str, result: Any, provenance: dict[str, Any] | None = None) -> None:
        """Store ``result`` of ``key`` with ``digest`` and ``provenance`` atomically, replacing what was there."""
        data = pickle.dumps({"key": key, "digest": digest, "provenance": provenance, "result": result}, protocol=PICKLE_PROTOCOL)
        write_bytes_atomic(self.file(key), data)

    def keys(self) -> list[str]:
        """The stored keys, sorted (temporaries and other files ignored)."""
        return sorted(p.name[: -len(SUFFIX)] for p in self.path.glob(f"*{SUFFIX}")
                      if p.is_file() and KEY_PATTERN.fullmatch(p.name[: -len(SUFFIX)]))
