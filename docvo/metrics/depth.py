"""Depth accuracy against ground truth: AbsRel, metric and median-scaled (Monodepth2's protocol).

``AbsRel = mean |d - d_gt| / d_gt`` over pixels with ``min_depth <= d_gt <= max_depth`` (the
network's range). The metric form needs no scaling (stereo training fixes the scale); the
median-scaled form (each image's ``d`` scaled by ``median(d_gt) / median(d)``) separates shape
from scale.
"""

from __future__ import annotations

from torch import Tensor


def depth_errors(depth: Tensor, depth_gt: Tensor, min_depth: float, max_depth: float) -> tuple[Tensor, Tensor, Tensor]:
    """Sums of ``|d - gt| / gt`` (metric, and with ``d`` scaled by ``median(gt) / median(d)`` per image)
    and the count of pixels with ``min_depth <= gt <= max_depth``; inputs ``(B, 1, H, W)``."""
    abs_rel, abs_rel_med, count = depth.new_zeros(()), depth.new_zeros(()), depth.new_zeros(())
    for d, g in zip(depth, depth_gt):
        valid = (g >= min_depth) & (g <= max_depth)
        if not valid.any():
            continue
        dv, gv = d[valid], g[valid]
        abs_rel = abs_rel + ((dv - gv).abs() / gv).sum()
        dm = dv * (gv.median() / dv.median())
        abs_rel_med = abs_rel_med + ((dm - gv).abs() / gv).sum()
        count = count + valid.sum()
    return abs_rel, abs_rel_med, count
