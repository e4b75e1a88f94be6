"""Shared fixtures of the reliability suite: a tiny textured-plane problem and a tiny corridor."""

from __future__ import annotations

import pytest

from reliability_data import plane_frames

from docvo.synthetic.corridor import AnalyticSequence, warmed_corridor


@pytest.fixture(scope="session")
def plane():
    """``plane_frames()`` in float32, built once."""
    return plane_frames()


@pytest.fixture(scope="session")
def tiny_corridor() -> AnalyticSequence:
    """6 frames at 48x16 of the analytic corridor (no GL), rendered once."""
    return warmed_corridor(6, (48, 16))


@pytest.fixture(autouse=True)
def _one_thread(one_torch_thread):
    """Every test here runs with one torch thread (tests/conftest.py)."""
