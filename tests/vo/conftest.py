"""Shared fixtures of the pipeline tests: a tiny analytic corridor (no GL needed)."""

import pytest

from docvo.synthetic.corridor import AnalyticSequence, warmed_corridor


@pytest.fixture(scope="session")
def corridor() -> AnalyticSequence:
    """12 frames at 96x32 of the ray-cast street corridor, rendered once per session."""
    return warmed_corridor(12, (96, 32))


@pytest.fixture(autouse=True)
def _one_thread(one_torch_thread):
    """Every test here runs with one torch thread (tests/conftest.py)."""
