"""The ResNet encoder (docvo.networks.resnet_encoder): feature strides and the size it accepts."""

from __future__ import annotations

import pytest
import torch

from docvo.networks.resnet_encoder import ResNetEncoder


@pytest.mark.parametrize("stages", [1, 2, 3, 4])
def test_encoder_feature_strides(stages: int) -> None:
    enc = ResNetEncoder(3, width=0.125, num_stages=stages, blocks_per_stage=1)
    feats = enc(torch.rand(1, 3, 64, 64))
    assert len(feats) == stages + 1
    for k, (f, c) in enumerate(zip(feats, enc.channels)):
        assert f.shape == (1, c, 64 // 2 ** (k + 1), 64 // 2 ** (k + 1))


def test_encoder_rejects_size_not_multiple_of_stride() -> None:
    with pytest.raises(ValueError, match="multiple of the encoder stride"):
        ResNetEncoder(3, 0.25, 3)(torch.rand(1, 3, 30, 96))
