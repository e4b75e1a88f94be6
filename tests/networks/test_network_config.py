"""The networks' hyper-parameters (docvo.networks.config) and the training presets built on them (docvo.training.config)."""

from __future__ import annotations

import pytest

from docvo.networks.config import DepthNetConfig
from docvo.training.config import default, sized, tiny


def test_config_validation_and_presets() -> None:
    with pytest.raises(ValueError, match="min_depth"):
        DepthNetConfig(min_depth=5.0, max_depth=1.0)
    with pytest.raises(ValueError, match="num_scales"):
        DepthNetConfig(num_stages=2, num_scales=4, height=64, width_px=64)
    for cfg in (tiny(), default(), sized(tiny(), 32, 96)):
        assert (cfg.depth.height, cfg.depth.width_px) == (cfg.height, cfg.width)
        assert cfg.lr_drop_step == (3 * cfg.steps) // 4
    assert default().lr == 1e-4 and default().depth.width == 1.0
