"""Figures without pyplot: ``matplotlib.figure.Figure`` objects saved atomically as files.

Library code never selects a global matplotlib backend (a notebook keeps its inline backend) and
never leaves a half-written image (the PNG goes through a temporary file and a rename).
"""

from __future__ import annotations

import io
import os
from typing import Any

from matplotlib.figure import Figure

from docvo.atomic_write import write_bytes_atomic


def new_figure(**kwargs: Any) -> Figure:
    """A figure detached from pyplot's state (``Figure(**kwargs)``); draw with ``fig.subplots()``."""
    return Figure(**kwargs)


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> None:
    """Render ``fig`` to ``path`` (format from the suffix) atomically."""
    buf = io.BytesIO()
    fmt = os.fspath(path).rsplit(".", 1)[-1].lower()
    fig.savefig(buf, format=fmt, dpi=dpi)
    write_bytes_atomic(path, buf.getvalue())
