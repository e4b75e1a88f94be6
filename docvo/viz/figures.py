"""Figures without pyplot: ``matplotlib.figure.Figure`` objects saved atomically as files.

Library code never selects a global matplotlib backend (a notebook keeps its inline backend) and
never leaves a half-written image (the PNG goes through a temporary file and a rename).
"""

from __future__ import annotations

import io
import os
import sys
from typing import Any

from matplotlib.figure import Figure

from docvo.data.atomic import write_bytes_atomic


def new_figure(**kwargs: Any) -> Figure:
    """A figure detached from pyplot's state (``Figure(**kwargs)``); draw with ``fig.subplots()``."""
    return Figure(**kwargs)


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> None:
    """Render ``fig`` to ``path`` (format from the suffix) atomically."""
    buf = io.BytesIO()
    fmt = os.fspath(path).rsplit(".", 1)[-1].lower()
    fig.savefig(buf, format=fmt, dpi=dpi)
    write_bytes_atomic(path, buf.getvalue())


def show_figure(fig: Figure, dpi: int = 110) -> None:
    """Display ``fig`` as a PNG in a notebook (any matplotlib backend, also under nbclient), then
    close it in pyplot if pyplot knows it, so that it is not displayed a second time."""
    try:
        from IPython.display import Image, display
    except ImportError as e:  # IPython comes with Jupyter; scripts save figures instead
        raise RuntimeError("show_figure needs IPython (run it in Jupyter, or use save_figure)") from e
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    pyplot = sys.modules.get("matplotlib.pyplot")  # never imported here: library code selects no backend
    if pyplot is not None:
        pyplot.close(fig)
    display(Image(buf.getvalue()))
