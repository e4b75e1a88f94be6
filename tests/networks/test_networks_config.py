"""Contracts of docvo.networks.config, the networks' hyper-parameters: torch-free, and a
configuration the networks cannot be built from is refused with the field's name (depth range,
output scales, an input size that is not a multiple of the encoder's stride, pose output scales).
The training presets built on them: tests/training/test_training_config.py."""

from __future__ import annotations

import subprocess
import sys

import pytest

from docvo.networks.config import DepthNetConfig, PoseNetConfig


def test_config_validation() -> None:
    """The depth range must be ordered and the output scales at most ``num_stages + 1``."""
    with pytest.raises(ValueError, match="min_depth"):
        DepthNetConfig(min_depth=5.0, max_depth=1.0)
    with pytest.raises(ValueError, match="num_scales"):
        DepthNetConfig(num_stages=2, num_scales=4, height=64, width_px=64)


def test_the_module_imports_without_torch() -> None:
    """The CLI and training configs read these without loading torch."""
    code = "import sys, docvo.networks.config; assert 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("make", [DepthNetConfig, PoseNetConfig])
def test_the_input_size_must_be_a_multiple_of_the_stride(make) -> None:
    """Total stride ``2^(num_stages + 1)``: 3 stages take 64x192 (stride 16) and refuse 72x192."""
    assert make(num_stages=3, height=64, width_px=192).height == 64
    with pytest.raises(ValueError, match="multiple of the stride 16"):
        make(num_stages=3, height=72, width_px=192)


@pytest.mark.parametrize("field", ["rotation_scale", "translation_scale"])
def test_pose_output_scales_must_be_positive(field) -> None:
    """A zero factor on the pose decoder's output would freeze that part of the pose."""
    with pytest.raises(ValueError, match="must be > 0"):
        PoseNetConfig(**{field: 0.0})
