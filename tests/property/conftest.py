"""Shared scenes of the correction property tests, as fixtures (no test module imports another)."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Callable

import pytest
import torch
from torch import Tensor

from docvo.geometry.se3 import pose_exp
from docvo.geometry.warp import project_to_source, unproject_target
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

#: Pose vector ``(r, t)`` of the second camera of :meth:`PlaneScenes.pair` (``T_prev_cur``).
XI_GT = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.4], dtype=torch.float64)


class PlaneScenes:
    """Two planes (seed 4, at 2 m and 5 m) seen from the origin and from ``XI_GT``."""

    xi_gt = XI_GT

    @staticmethod
    @lru_cache(maxsize=None)
    def pair(dtype: torch.dtype = torch.float32, H: int = 24, W: int = 64) -> tuple[Tensor, ...]:
        """``(ip, ic, dp, dc, K, T_gt)``: images ``(1, 3, H, W)``, depths ``(1, 1, H, W)``, ``K (3, 3)``
        and ``T_gt = T_prev_cur (4, 4)`` in ``dtype`` (cached: treat as read-only)."""
        K = default_intrinsics(H, W)
        planes = two_planes(seed=4, near=2.0, far=5.0)
        T_gt = pose_exp(XI_GT)
        ip, dp, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
        ic, dc, _ = render_planes(planes, T_gt, K, H, W)
        cast = lambda x: x[None].to(dtype)  # noqa: E731
        return cast(ip), cast(ic), cast(dp), cast(dc), K.to(dtype), T_gt.to(dtype)

    @staticmethod
    def perturbed(T_gt: Tensor, B: int, rot_deg: float, trans_m: float, seed: int) -> Tensor:
        """``(B, 4, 4)``: ``T_gt`` times a random rotation of ``rot_deg`` and translation of ``trans_m``."""
        g = torch.Generator().manual_seed(seed)
        r = torch.randn(B, 3, generator=g, dtype=torch.float64)
        t = torch.randn(B, 3, generator=g, dtype=torch.float64)
        r = r / r.norm(dim=-1, keepdim=True) * math.radians(rot_deg)
        t = t / t.norm(dim=-1, keepdim=True) * trans_m
        return (T_gt.double() @ pose_exp(torch.cat([r, t], -1))).to(T_gt.dtype)


@pytest.fixture(scope="session")
def scenes() -> PlaneScenes:
    """The two-plane scenes of the correction tests."""
    return PlaneScenes()


def _off_kink_pixels(depth: Tensor, K: Tensor, T: Tensor, margin: float = 0.02) -> Tensor:
    """Valid pixels ``(B, H, W)`` whose sample position under ``T (B, 4, 4)`` is at least ``margin`` px
    from integer coordinates in both axes: there bilinear sampling is smooth, so finite differences
    are meaningful.  ``depth (B, 1, H, W)``, ``K (3, 3)``."""
    uv, _, valid = project_to_source(unproject_target(depth, K[None]), T, K[None])
    frac = uv - uv.floor()
    return ((frac > margin) & (frac < 1 - margin)).all(-1) & valid[:, 0]


@pytest.fixture(scope="session")
def off_kink_pixels() -> Callable[..., Tensor]:
    """The selector of smooth (off-kink) valid pixels: ``(depth, K, T, margin=0.02) -> (B, H, W)``."""
    return _off_kink_pixels


def spread_subset(mask: Tensor, at_most: int = 48) -> Tensor:
    """``mask`` (bool, any shape) with at most ``at_most`` of its True entries kept, evenly spread
    over them in flattened order.  A Jacobian check costs one backward pass per output entry, and
    every pixel is an independent instance of the same chain rule, so a spread subset checks the
    same property as all of them at a fraction of the time."""
    idx = mask.flatten().nonzero()[:, 0]
    if len(idx) <= at_most:
        return mask
    out = torch.zeros(mask.numel(), dtype=torch.bool)
    out[idx[torch.linspace(0, len(idx) - 1, at_most).round().long()]] = True
    return out.reshape(mask.shape)


@pytest.fixture(scope="session")
def at_most_pixels() -> Callable[..., Tensor]:
    """:func:`spread_subset`: ``(mask, at_most=48) -> mask`` with at most ``at_most`` entries True."""
    return spread_subset
