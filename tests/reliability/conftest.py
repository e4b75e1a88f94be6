"""Shared fixtures of the reliability suite: a tiny textured-plane problem and a tiny corridor."""

from __future__ import annotations

import pytest
import torch

from reliability_data import plane_frames

from docvo.testing.analytic_sequence import AnalyticSequence, corridor_sequence


@pytest.fixture(scope="session")
def plane():
    """``plane_frames()`` in float32, built once."""
    return plane_frames()


@pytest.fixture(scope="session")
def tiny_corridor() -> AnalyticSequence:
    """6 frames at 48x16 of the analytic corridor (no GL), rendered once."""
    seq = corridor_sequence(6, (48, 16), seed=0)
    for i in range(len(seq)):
        seq.image(i)
    return seq


@pytest.fixture(autouse=True)
def one_torch_thread():
    """One torch thread per test (the machine is shared)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
