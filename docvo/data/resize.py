"""A sequence at another resolution: :class:`ResizedSequence` and the resizing rules it applies.

Resizing follows the project's half-pixel rule, ``u' = (u + 0.5) s - 0.5``
(:func:`docvo.geometry.camera.scale_intrinsics`): images with ``cv2.INTER_AREA`` (``INTER_LINEAR`` when
enlarging), depth and masks with ``cv2.INTER_NEAREST_EXACT``, which picks the source pixel whose
centre is nearest under that same rule and never blends depths across an edge or with 0 (invalid).
"""

from __future__ import annotations

import cv2
import numpy as np
import torch

from docvo.data.sequence import Sequence, check_frame_image
from docvo.geometry.camera import scale_intrinsics


def resize_image(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``(H, W, C)`` float image to ``size = (W', H')`` (area average when shrinking)."""
    if (image.shape[1], image.shape[0]) == tuple(size):
        return image
    shrink = size[0] < image.shape[1] or size[1] < image.shape[0]
    return cv2.resize(image, tuple(size), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def resize_nearest(array: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Depth or mask ``(H, W)`` to ``size = (W', H')`` by nearest pixel centre (no blending)."""
    if (array.shape[1], array.shape[0]) == tuple(size):
        return array
    dtype = array.dtype
    src = array.astype(np.uint8) if dtype == bool else array
    out = cv2.resize(src, tuple(size), interpolation=cv2.INTER_NEAREST_EXACT)
    return out.astype(dtype)


def scaled_intrinsics(K: np.ndarray, from_size: tuple[int, int], to_size: tuple[int, int]) -> np.ndarray:
    """``K`` of an image resized from ``from_size`` to ``to_size`` (both ``(W, H)``), float64."""
    sx, sy = to_size[0] / from_size[0], to_size[1] / from_size[1]
    return scale_intrinsics(torch.as_tensor(np.asarray(K, dtype=np.float64)), sx, sy).numpy()


class ResizedSequence:
    """A view of ``seq`` at the working resolution ``size = (W, H)``; poses and metadata unchanged."""

    def __init__(self, seq: Sequence, size: tuple[int, int]) -> None:
        if len(size) != 2 or min(int(size[0]), int(size[1])) < 1:
            raise ValueError(f"working size must be (W, H) with W, H >= 1, got {tuple(size)}")
        self.base = seq
        self.size = (int(size[0]), int(size[1]))
        self.K = scaled_intrinsics(seq.K, tuple(seq.size), self.size)
        self.poses = seq.poses
        self.meta = seq.meta

    def __len__(self) -> int:
        return len(self.base)

    def image(self, i: int) -> np.ndarray:
        # Checked at the stored size: resizing would hide a wrong-size frame and smear a NaN.
        return resize_image(check_frame_image(self.base.image(i), tuple(self.base.size), f"image of frame {i}"), self.size)

    def depth(self, i: int) -> np.ndarray | None:
        d = self.base.depth(i)
        return None if d is None else resize_nearest(d, self.size)

    def explainable_mask(self, i: int) -> np.ndarray | None:
        m = self.base.explainable_mask(i)
        return None if m is None else resize_nearest(m, self.size)


def at_resolution(seq: Sequence, size: tuple[int, int] | None) -> Sequence:
    """``seq`` itself when ``size`` is None or its own size, else a :class:`ResizedSequence`."""
    if size is None or tuple(size) == tuple(seq.size):
        return seq
    return ResizedSequence(seq, size)
