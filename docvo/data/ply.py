"""PLY point-cloud files: binary little-endian, ``float x, y, z`` and ``uchar red, green, blue``."""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import ArrayLike

from docvo.data.atomic import write_bytes_atomic


def write_ply(path: str | os.PathLike[str], points: ArrayLike, colors: ArrayLike, comment: str | None = None) -> None:
    """Write ``points (M, 3)`` (stored as float32) with ``colors (M, 3)`` uint8 RGB to ``path``
    atomically, with an optional one-line ``comment`` in the header."""
    points = np.asarray(points)
    colors = np.asarray(colors)
    if points.ndim != 2 or points.shape[1] != 3 or colors.shape != points.shape:
        raise ValueError(f"expected points (M, 3) and colors (M, 3), got {points.shape} and {colors.shape}")
    if comment is not None and "\n" in comment:
        raise ValueError("a PLY comment is one line")
    header = (
        "ply\nformat binary_little_endian 1.0\n" + (f"comment {comment}\n" if comment is not None else "")
        + f"element vertex {len(points)}\nproperty float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    )
    rec = np.zeros(len(points), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    rec["x"], rec["y"], rec["z"] = points.T
    rec["r"], rec["g"], rec["b"] = colors.T
    write_bytes_atomic(path, header.encode("ascii") + rec.tobytes())
