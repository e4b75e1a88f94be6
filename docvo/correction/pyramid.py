"""Coarse-to-fine image pyramids for the online correction (DSO / inverse-compositional style).

Level 0 is the input resolution; level ``l`` halves level ``l - 1`` in each axis by 2x2 blocks
(``H_l = H_{l-1} // 2``; an odd last row or column is dropped).  The optimiser runs on the coarsest
level first and hands its best pose to the next finer one (see :mod:`docvo.correction.refine`).

What each map becomes at the next level, and why:

* **images** and **explainability**: the mean of each 2x2 block (``avg_pool2d``), i.e. box
  filtering before decimation.  The explainability is a soft weight in [0, 1], so its block mean
  is the fraction of the block that is explainable.
* **intrinsics**: :func:`docvo.geometry.camera.scale_intrinsics` with ``s = 1/2`` (half-pixel rule
  ``u' = (u + 0.5) / 2 - 0.5``).  A 2x2 block starting at even ``(2u', 2v')`` has its centre at
  ``2u' + 0.5``, which is exactly the rule, also when an odd last column is dropped.
* **depth** (planar z, 0 = invalid): a block whose four depths are all valid and lie on one surface
  (``max / min <= DEPTH_RATIO``) gets the *harmonic* mean ``1 / mean(1 / d)``.  For a planar patch
  the inverse depth is affine in the pixel coordinates, so this is the exact depth at the block
  centre (the arithmetic mean is not).  Any other block (a depth edge, or a pixel without geometry)
  is invalid at the coarse level: its colour mixes two surfaces (or a surface and the background)
  that no single 3-D point explains, so it would only add outliers; invalid pixels never enter the
  energy.  Nearest-neighbour decimation would instead read the depth half a fine pixel away from
  the coarse pixel centre (a bias on slanted surfaces such as a road), and min-pooling biases every
  slanted block towards the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from docvo.geometry.camera import scale_intrinsics

#: Largest ``max / min`` of the four valid depths of a 2x2 block that still counts as one surface.
#: A plane seen at 0.5 px per block step changes depth by far less (e.g. a road 1.6 m below a
#: KITTI-like camera changes depth by under 10 % per pixel except within ~10 px of the horizon);
#: object boundaries in the street and room scenes jump by more (a pole at 8 m in front of a
#: facade at 15 m: ratio 1.9).
DEPTH_RATIO = 1.25

#: Smallest side (pixels) of the coarsest level: bilinear sampling and its gradient need 2x2
#: patches, and a coarse level needs enough pixels for the truncation statistics to mean anything.
MIN_LEVEL_SIDE = 8


def downsample_image(image: Tensor) -> Tensor:
    """``(B, C, H, W) -> (B, C, H // 2, W // 2)``: mean of each 2x2 block."""
    return F.avg_pool2d(image, kernel_size=2, stride=2)


def downsample_depth(depth: Tensor, ratio: float = DEPTH_RATIO) -> Tensor:
    """``(B, 1, H, W) -> (B, 1, H // 2, W // 2)`` planar depth (0 = invalid), see the module docstring.

    A block gets the harmonic mean of its four depths when all are > 0 and ``max / min <= ratio``,
    else 0.
    """
    B, _, H, W = depth.shape
    blocks = depth[..., : H // 2 * 2, : W // 2 * 2].reshape(B, 1, H // 2, 2, W // 2, 2)
    blocks = blocks.permute(0, 1, 2, 4, 3, 5).reshape(B, 1, H // 2, W // 2, 4)
    lo = blocks.min(-1).values
    hi = blocks.max(-1).values
    one_surface = (lo > 0) & (hi <= ratio * lo)
    safe = torch.where(blocks > 0, blocks, torch.ones_like(blocks))
    harmonic = 1.0 / (1.0 / safe).mean(-1)
    return torch.where(one_surface, harmonic, torch.zeros_like(harmonic))


@dataclass(frozen=True)
class PyramidLevel:
    """One level's frames: ``images``/``depths``/``explains`` in the caller's frame order, ``K (B, 3, 3)``."""

    images: tuple[Tensor, ...]
    depths: tuple[Tensor, ...]
    explains: tuple[Tensor | None, ...]
    K: Tensor

    @property
    def size(self) -> tuple[int, int]:
        """``(H, W)``."""
        return tuple(self.images[0].shape[-2:])  # type: ignore[return-value]


def max_pyramid_levels(H: int, W: int) -> int:
    """The most levels an ``H x W`` image allows (coarsest sides >= ``MIN_LEVEL_SIDE``); at least 1."""
    levels = 1
    while min(H >> levels, W >> levels) >= MIN_LEVEL_SIDE:
        levels += 1
    return levels


def check_pyramid_size(levels: int, H: int, W: int) -> None:
    """Raise a ValueError naming ``pyramid_levels`` when the coarsest level would be too small."""
    h, w = H >> (levels - 1), W >> (levels - 1)
    if min(h, w) < MIN_LEVEL_SIDE:
        raise ValueError(
            f"DOCConfig.pyramid_levels={levels} makes the coarsest level {h}x{w} (H x W) from {H}x{W}; "
            f"each side must stay >= {MIN_LEVEL_SIDE} px: use fewer levels or larger images"
        )


def build_pyramid(
    images: tuple[Tensor, ...], depths: tuple[Tensor, ...], explains: tuple[Tensor | None, ...], K: Tensor, levels: int
) -> list[PyramidLevel]:
    """Levels ``0 .. levels - 1`` (finest first) of a set of frames.

    Args:
        images: ``(B, C, H, W)`` per frame (batch 1 broadcasts, and stays batch 1).
        depths: ``(B, 1, H, W)`` per frame.
        explains: ``(B, 1, H, W)`` or None per frame.
        K: ``(B, 3, 3)`` intrinsics of level 0.
        levels: number of levels (>= 1).
    """
    if levels < 1:
        raise ValueError(f"pyramid levels must be >= 1, got {levels}")
    if levels > 1:
        check_pyramid_size(levels, *images[0].shape[-2:])
    out = [PyramidLevel(tuple(images), tuple(depths), tuple(explains), K)]
    for _ in range(1, levels):
        p = out[-1]
        out.append(
            PyramidLevel(
                tuple(downsample_image(i) for i in p.images),
                tuple(downsample_depth(d) for d in p.depths),
                tuple(None if m is None else downsample_image(m) for m in p.explains),
                scale_intrinsics(p.K, 0.5, 0.5),
            )
        )
    return out
