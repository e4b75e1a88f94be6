"""The Depth-CNN (docvo.networks.depth_net): output shapes and ranges, the disparity-depth map, size
handling and bad images."""

from __future__ import annotations

import pytest
import torch

from docvo.networks.config import DepthNetConfig
from docvo.networks.depth_net import DepthNet, depth_to_disp, disp_to_depth


def small_depth(**kw) -> DepthNet:
    return DepthNet(DepthNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, num_scales=3, height=32, width_px=96, **kw))


def test_depth_outputs_shapes_and_ranges() -> None:
    torch.manual_seed(0)
    net = small_depth(min_depth=0.5, max_depth=80.0)
    out = net(torch.rand(2, 3, 32, 96))
    assert len(out.disparity) == len(out.depth) == len(out.explainability) == 3
    for s in range(3):
        shape = (2, 1, 32 // 2**s, 96 // 2**s)
        for t in (out.disparity[s], out.depth[s], out.explainability[s]):
            assert t.shape == shape and torch.isfinite(t).all()
        assert ((out.disparity[s] > 0) & (out.disparity[s] < 1)).all()
        assert ((out.explainability[s] > 0) & (out.explainability[s] < 1)).all()
        assert ((out.depth[s] > 0.5) & (out.depth[s] < 80.0)).all()


def test_disp_to_depth_range_and_inverse() -> None:
    s = torch.tensor([0.0, 0.25, 1.0], dtype=torch.float64)
    d = disp_to_depth(s, 0.5, 80.0)
    assert d[0] == pytest.approx(80.0) and d[2] == pytest.approx(0.5)
    assert torch.allclose(depth_to_disp(d, 0.5, 80.0), s)


def test_depth_predict_any_size_restores_mode() -> None:
    net = small_depth().train()
    depth, explain = net.predict(torch.rand(1, 3, 50, 170))
    assert depth.shape == explain.shape == (1, 1, 50, 170)
    assert net.training
    assert ((depth > net.config.min_depth) & (depth < net.config.max_depth)).all()


def test_networks_reject_bad_images() -> None:
    with pytest.raises(ValueError, match=r"\(B, 3, H, W\)"):
        small_depth()(torch.rand(1, 1, 32, 96))
