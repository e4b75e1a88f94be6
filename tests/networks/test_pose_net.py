"""The Pose-CNN (docvo.networks.pose_net): rigid transforms, per-component output scales, size handling."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from docvo.networks.config import PoseNetConfig
from docvo.networks.pose_net import PoseNet


def small_pose() -> PoseNet:
    return PoseNet(PoseNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, height=32, width_px=96))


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
