"""Contracts of docvo.vo.depth_accuracy.sequence_depth_metrics: AbsRel (metric and median-scaled)
pooled over every valid pixel of every frame with ground truth (in the network's depth range),
frames without ground truth skipped, and a sequence without any refused. A stand-in network with a
known answer makes each number exact."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from docvo.networks.config import DepthNetConfig
from docvo.vo.depth_accuracy import sequence_depth_metrics

H, W = 4, 6


class ConstantDepthNet:
    """Predicts ``value`` metres everywhere (the DepthNet.predict hook and its config)."""

    config = DepthNetConfig(min_depth=0.5, max_depth=10.0, num_stages=1, num_scales=1, height=8, width_px=8)

    def __init__(self, value: float) -> None:
        self.value = value

    def predict(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        B, _, h, w = image.shape
        return torch.full((B, 1, h, w), self.value), torch.ones(B, 1, h, w)


class Frames:
    """Three frames: no ground truth, then 2 m with one pixel of no data and one beyond ``max_depth``,
    then 2 m everywhere."""

    def __len__(self) -> int:
        return 3

    def image(self, i: int) -> np.ndarray:
        return np.full((H, W, 3), 0.5, np.float32)

    def depth(self, i: int) -> np.ndarray | None:
        if i == 0:
            return None
        d = np.full((H, W), 2.0, np.float32)
        if i == 1:
            d[0, 0], d[0, 1] = 0.0, 20.0
        return d


def test_the_errors_are_pooled_over_the_valid_pixels_of_frames_with_ground_truth():
    """A network that predicts 3 m where the truth is 2 m: AbsRel 0.5 exactly, median-scaled 0, over
    the 2 * 24 - 2 pixels whose truth lies in [min_depth, max_depth]."""
    m = sequence_depth_metrics(ConstantDepthNet(3.0), Frames())
    assert m["pixels"] == 2 * H * W - 2
    assert m["abs_rel"] == pytest.approx(0.5) and m["abs_rel_median_scaled"] == pytest.approx(0.0, abs=1e-7)


def test_a_sequence_without_ground_truth_depth_is_refused():
    """No frame with depth in the network's range: a ValueError that says so."""

    class NoDepth(Frames):
        def depth(self, i: int) -> None:
            return None

    with pytest.raises(ValueError, match="no ground-truth depth in the network's range"):
        sequence_depth_metrics(ConstantDepthNet(3.0), NoDepth())
