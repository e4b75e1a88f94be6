"""Depth-CNN and Pose-CNN: output shapes, ranges, rigid transforms, size handling."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from docvo.networks.config import DepthNetConfig, PoseNetConfig
from docvo.networks.depth_net import DepthNet, depth_to_disp, disp_to_depth
from docvo.networks.pose_net import PoseNet
from docvo.networks.resnet_encoder import ResNetEncoder
from docvo.training.config import default, sized, tiny


def small_depth(**kw) -> DepthNet:
    return DepthNet(DepthNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, num_scales=3, height=32, width_px=96, **kw))


def small_pose() -> PoseNet:
    return PoseNet(PoseNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, height=32, width_px=96))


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


def test_pose_net_returns_rigid_transform() -> None:
    torch.manual_seed(1)
    net = small_pose()
    a, b = torch.rand(3, 3, 32, 96), torch.rand(3, 3, 32, 96)
    T = net(a, b)
    assert T.shape == (3, 4, 4)
    R = T[:, :3, :3]
    assert torch.allclose(R @ R.transpose(1, 2), torch.eye(3).expand(3, 3, 3), atol=1e-6)
    assert torch.allclose(torch.linalg.det(R), torch.ones(3), atol=1e-6)
    assert torch.equal(T[:, 3], torch.tensor([0.0, 0.0, 0.0, 1.0]).expand(3, 4))
    # Monodepth2's 0.01 output scaling: an untrained network predicts a small motion.
    assert net.forward_xi(a, b).abs().max() < 0.1
    # Temporal order matters: swapping the frames changes the prediction.
    assert not torch.allclose(net.forward_xi(a, b), net.forward_xi(b, a))


def test_pose_output_scales_apply_per_component() -> None:
    """``rotation_scale`` multiplies the axis-angle and ``translation_scale`` the translation of the
    same raw decoder output (same weights, so the ratio is exactly the ratio of the scales)."""
    torch.manual_seed(0)
    cfg = PoseNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, height=32, width_px=96)
    a = PoseNet(cfg)
    b = PoseNet(replace(cfg, rotation_scale=0.02, translation_scale=0.5))
    b.load_state_dict(a.state_dict())
    x, y = torch.rand(2, 3, 32, 96), torch.rand(2, 3, 32, 96)
    xa, xb = a.forward_xi(x, y), b.forward_xi(x, y)
    torch.testing.assert_close(xb[:, :3], 2.0 * xa[:, :3])
    torch.testing.assert_close(xb[:, 3:], 50.0 * xa[:, 3:])
    with pytest.raises(ValueError, match="translation_scale"):
        PoseNetConfig(translation_scale=0.0)


def test_pose_predict_resizes_and_matches_forward_in_eval() -> None:
    net = small_pose().eval()
    a, b = torch.rand(1, 3, 32, 96), torch.rand(1, 3, 32, 96)
    assert torch.allclose(net.predict(a, b), net(a, b))
    assert net.predict(torch.rand(2, 3, 40, 120), torch.rand(2, 3, 40, 120)).shape == (2, 4, 4)
    with pytest.raises(ValueError, match="differ"):
        net.predict(torch.rand(1, 3, 32, 96), torch.rand(1, 3, 64, 96))


def test_networks_reject_bad_images() -> None:
    with pytest.raises(ValueError, match=r"\(B, 3, H, W\)"):
        small_depth()(torch.rand(1, 1, 32, 96))


def test_config_validation_and_presets() -> None:
    with pytest.raises(ValueError, match="min_depth"):
        DepthNetConfig(min_depth=5.0, max_depth=1.0)
    with pytest.raises(ValueError, match="num_scales"):
        DepthNetConfig(num_stages=2, num_scales=4, height=64, width_px=64)
    for cfg in (tiny(), default(), sized(tiny(), 32, 96)):
        assert (cfg.depth.height, cfg.depth.width_px) == (cfg.height, cfg.width)
        assert cfg.lr_drop_step == (3 * cfg.steps) // 4
    assert default().lr == 1e-4 and default().depth.width == 1.0
