"""The frame files of a folder in frame order: by the number in their names, never as strings.

A folder of ``0.png ... 59.png`` sorted as strings reads ``0, 1, 10, 11, ..., 2, ...``, which pairs
every frame with another frame's pose without any error.  Here names are ordered by their digits
(``frame_2.png`` before ``frame_10.png``; KITTI's zero-padded ``000010.png`` alike), and two files
that name the same frame number (``1.png`` and ``01.png``) are refused.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Iterable

from docvo.errors import DataFormatError

_DIGITS = re.compile(r"(\d+)")


def frame_key(path: Path) -> tuple:
    """Sort key of a file name: its text and digit runs, the digits as numbers."""
    return tuple(int(part) if part.isdigit() else part for part in _DIGITS.split(path.stem))


def frame_files(folder: Path, suffixes: Iterable[str]) -> list[Path]:
    """The files of ``folder`` whose suffix (case-insensitive) is one of ``suffixes``, in frame order.

    Raises:
        DataFormatError: two files whose names differ only in leading zeros (the same frame twice).
    """
    wanted = {s.lower() for s in suffixes}
    files = sorted((p for p in Path(folder).iterdir() if p.suffix.lower() in wanted and p.is_file()), key=lambda p: (frame_key(p), p.name))
    for a, b in zip(files, files[1:]):
        if frame_key(a) == frame_key(b):
            raise DataFormatError(f"{folder}: {a.name} and {b.name} name the same frame; keep one of them")
    return files
