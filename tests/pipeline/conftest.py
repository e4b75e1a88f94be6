"""Shared fixtures of the pipeline tests: a tiny analytic corridor (no GL needed)."""

import pytest

from docvo.testing.analytic_sequence import AnalyticSequence, corridor_sequence


@pytest.fixture(scope="session")
def corridor() -> AnalyticSequence:
    """12 frames at 96x32 of the ray-cast street corridor, rendered once per session."""
    seq = corridor_sequence(12, (96, 32), seed=0)
    for i in range(len(seq)):
        seq.image(i)
    return seq


@pytest.fixture(autouse=True)
def one_torch_thread():
    """One torch thread per test: the machine is shared, and OpenMP threads competing for its cores
    make the correction many times slower."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
