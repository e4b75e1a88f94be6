"""Contracts of docvo.training.config: the presets keep the networks' input size equal to the
training size, the learning rate drops for the last quarter, a config survives its dict form, and
bad values are refused with the field's name."""

from __future__ import annotations

from dataclasses import replace

import pytest

from docvo.networks.config import DepthNetConfig
from docvo.training.config import PRESETS, TrainConfig, default, preset, sized, tiny


def test_presets() -> None:
    """Every preset (and a preset at another size) trains its networks at its own size, and drops
    the rate at three quarters of the steps; the default is the paper's rate and full width."""
    for cfg in (tiny(), default(), sized(tiny(), 32, 96)):
        assert (cfg.depth.height, cfg.depth.width_px) == (cfg.height, cfg.width)
        assert cfg.lr_drop_step == (3 * cfg.steps) // 4
    assert default().lr == 1e-4 and default().depth.width == 1.0


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_a_config_survives_its_dict_form(name: str) -> None:
    """``TrainConfig.from_dict(c.to_dict()) == c`` (nested network configs included)."""
    c = sized(preset(name), 32, 96)
    assert TrainConfig.from_dict(c.to_dict()) == c


def test_unknown_names_are_refused() -> None:
    """An unknown dict key or preset name is a ValueError that names it."""
    with pytest.raises(ValueError, match=r"unknown TrainConfig fields: \['stepz'\]"):
        TrainConfig.from_dict({**tiny().to_dict(), "stepz": 3})
    with pytest.raises(ValueError, match="unknown config 'huge'"):
        preset("huge")


@pytest.mark.parametrize("changes, message", [
    ({"depth": DepthNetConfig(height=64, width_px=192)}, "depth network input 64x192 differs from the training size"),
    ({"supervision": "teacher"}, "supervision must be one of"),
    ({"steps": 0}, "steps and batch_size must be >= 1"),
    ({"batch_size": 0}, "steps and batch_size must be >= 1"),
    ({"num_threads": -1}, "num_threads must be >= 0"),
])
def test_bad_values_name_the_field(changes: dict, message: str) -> None:
    """A network size other than the training size, an unknown supervision, no steps or batch, or
    negative threads: a ValueError naming the field."""
    with pytest.raises(ValueError, match=message):
        replace(default(), **changes)
