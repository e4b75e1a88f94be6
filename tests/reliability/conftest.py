"""Shared fixtures of the reliability suite: a tiny textured-plane problem, a tiny corridor, and a
tiny on-disk sequence."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from docvo.synthetic.corridor import AnalyticSequence, corridor_sequence, warmed_corridor
from docvo.synthetic.planes import sliding_plane_frames
from docvo.testing.dataset_layouts import write_kitti_odometry

TINY_FRAMES, TINY_SIZE = 3, (24, 16)  # the tiny on-disk sequence: frames, (W, H)


@pytest.fixture(scope="session")
def plane():
    """``sliding_plane_frames()`` (16 x 24, float32), built once."""
    return sliding_plane_frames()


@pytest.fixture(scope="session")
def tiny_corridor() -> AnalyticSequence:
    """6 frames at 48x16 of the analytic corridor (no GL), rendered once."""
    return warmed_corridor(6, (48, 16))


@pytest.fixture(scope="session")
def tiny_sequence_shape() -> tuple[int, tuple[int, int]]:
    """``(frames, (W, H))`` of the sequence :func:`write_tiny_sequence` writes."""
    return TINY_FRAMES, TINY_SIZE


@pytest.fixture(scope="session")
def write_tiny_sequence() -> Callable[[Path], Path]:
    """A writer ``out -> out`` of a 3-frame 24x16 sequence in the KITTI-odometry layout of ``docvo
    render`` (the analytic corridor, no GL), every file present."""

    def write(out: Path) -> Path:
        seq = corridor_sequence(TINY_FRAMES, TINY_SIZE, seed=0)
        return write_kitti_odometry(seq, out, meta={"seed": 0, "frames": TINY_FRAMES, "size": list(TINY_SIZE)})

    return write


@pytest.fixture(autouse=True)
def _one_thread(one_torch_thread):
    """Every test here runs with one torch thread (tests/conftest.py)."""
