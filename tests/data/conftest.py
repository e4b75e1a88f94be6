"""Fixtures of the data tests: a tiny real-KITTI-odometry layout written by hand."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import cv2
import numpy as np
import pytest


def _write_kitti_odometry(root: Path, n: int = 3, with_poses: bool = True) -> Path:
    """``root/sequences/07`` with 20x10 stereo PNGs (left frame i all ``10 i``), calib.txt (fx 700,
    baseline 0.54 m, camera 2 0.06 m right of camera 0), times.txt and, with ``with_poses``,
    ``root/poses/07.txt`` (camera 0 moving 1 m a frame along z)."""
    seq = root / "sequences" / "07"
    for cam in ("image_2", "image_3"):
        (seq / cam).mkdir(parents=True)
        for i in range(n):
            cv2.imwrite(str(seq / cam / f"{i:06d}.png"), np.full((10, 20, 3), 10 * i, np.uint8))
    fx, b = 700.0, 0.54
    P = lambda tx: f"{fx} 0 600 {tx} 0 {fx} 180 0 0 0 1 0"  # noqa: E731
    (seq / "calib.txt").write_text(f"P0: {P(0)}\nP1: {P(-fx * 0.54)}\nP2: {P(fx * 0.06)}\n"
                                   f"P3: {P(-fx * (b - 0.06))}\nTr: 1 0 0 0 0 1 0 0 0 0 1 0\n")
    (seq / "times.txt").write_text("".join(f"{0.1 * i}\n" for i in range(n)))
    if with_poses:
        (root / "poses").mkdir()
        lines = [f"1 0 0 0 0 1 0 0 0 0 1 {float(i)}" for i in range(n)]
        (root / "poses" / "07.txt").write_text("\n".join(lines) + "\n")
    return seq


@pytest.fixture
def kitti_odometry(tmp_path: Path) -> Callable[..., Path]:
    """A factory ``kitti_odometry(n=3, with_poses=True) -> sequence directory`` under ``tmp_path``
    (see ``_write_kitti_odometry``)."""
    return lambda n=3, with_poses=True: _write_kitti_odometry(tmp_path, n, with_poses)
