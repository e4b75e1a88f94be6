"""Depth AbsRel sums (docvo.metrics.depth): exact depth scores 0, a scaled depth scores its scale
error metrically and 0 after median scaling, and only ground truth within the range counts."""

from __future__ import annotations

import pytest
import torch

from docvo.metrics.depth import depth_errors


def test_exact_and_scaled_depth() -> None:
    """Twice the true depth: |2g - g| / g = 1 at every pixel (sum = count); median scaling removes it."""
    torch.manual_seed(0)
    gt = 1.0 + 10.0 * torch.rand(2, 1, 4, 6, dtype=torch.float64)
    abs_rel, abs_rel_med, count = depth_errors(gt, gt, 0.5, 80.0)
    assert count == 48 and abs_rel == 0 and abs_rel_med == 0
    abs_rel, abs_rel_med, count = depth_errors(2 * gt, gt, 0.5, 80.0)
    assert count == 48
    assert float(abs_rel) == pytest.approx(48.0)
    assert float(abs_rel_med) == pytest.approx(0.0, abs=1e-12)


def test_only_ground_truth_in_range_counts() -> None:
    """Pixels with ground truth outside [min_depth, max_depth] (0 = none) are left out; an image with
    none in range adds nothing."""
    gt = torch.tensor([[[[0.0, 1.0, 2.0, 100.0]]], [[[0.0, 0.0, 0.0, 0.0]]]], dtype=torch.float64)
    depth = torch.full_like(gt, 3.0)
    abs_rel, _, count = depth_errors(depth, gt, 0.5, 80.0)
    assert count == 2
    assert float(abs_rel) == pytest.approx(2.0 / 1.0 + 1.0 / 2.0)
