"""Fixtures of the training tests: small stereo corridors (docvo.synthetic.stereo_corridor) and a CPU-sized config."""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import pytest

from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.training.config import TrainConfig, sized, tiny


@pytest.fixture(scope="session")
def sequence() -> StereoCorridor:
    """6 frames at 96x32."""
    return StereoCorridor(n=6, seed=0)


@pytest.fixture(scope="session")
def val_sequence() -> StereoCorridor:
    """4 frames of another texture seed, at a shorter step."""
    return StereoCorridor(n=4, seed=7, step=0.3)


def small_train_config(steps: int = 40, **overrides) -> TrainConfig:
    """The tiny preset at 32x96 (stride 16), batch 2, lr 1e-3, logging every step, no periodic
    checkpoints or validation, one thread."""
    cfg = sized(tiny(), 32, 96)
    return replace(cfg, steps=steps, batch_size=2, lr=1e-3, log_every=1, checkpoint_every=0, val_every=0, num_threads=1,
                   **overrides)


@pytest.fixture(scope="session")
def make_config() -> Callable[..., TrainConfig]:
    """``make_config(steps=40, **overrides)``: :func:`small_train_config`."""
    return small_train_config
