"""Fixtures: small analytic stereo sequences (see ``analytic_data``)."""

from __future__ import annotations

import pytest

from analytic_data import AnalyticSequence


@pytest.fixture(scope="session")
def sequence() -> AnalyticSequence:
    return AnalyticSequence(n=6, seed=0)


@pytest.fixture(scope="session")
def val_sequence() -> AnalyticSequence:
    return AnalyticSequence(n=4, seed=7, step=0.3)
