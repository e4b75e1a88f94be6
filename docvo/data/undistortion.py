"""Radial-tangential (OpenCV ``k1 k2 p1 p2 [k3]``) undistortion of real images to the same ``K``.

Images are resampled bilinearly; depth maps with nearest-neighbour remapping, so that no depth is
ever blended across an edge or with 0 (invalid).  Pixels that map outside the raw image become 0,
which for depth means "no data".  The maps are built once per camera (float32, not OpenCV's
fixed-point ones).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray


class Undistorter:
    """Undistorts the images of one camera ``K`` ``(3, 3)`` with ``distortion`` ``(4,)`` or ``(5,)`` at
    ``size = (W, H)``; a no-op when every coefficient is 0."""

    def __init__(self, K: ArrayLike, distortion: ArrayLike, size: tuple[int, int]) -> None:
        self.K = np.asarray(K, dtype=np.float64)
        self.distortion = np.asarray(distortion, dtype=np.float64)
        if self.K.shape != (3, 3):
            raise ValueError(f"K must be a (3, 3) matrix, got shape {self.K.shape}")
        if not np.isfinite(self.K).all():
            raise ValueError(f"K must be finite, got {self.K.tolist()}")
        if self.distortion.shape not in ((4,), (5,)) or not np.isfinite(self.distortion).all():
            raise ValueError(f"radial-tangential distortion needs 4 or 5 finite coefficients, got {self.distortion.tolist()}")
        self.maps: tuple[NDArray[np.float32], NDArray[np.float32]] | None = None
        if np.any(self.distortion != 0):
            self.maps = cv2.initUndistortRectifyMap(self.K, self.distortion, None, self.K, tuple(size), cv2.CV_32FC1)

    @property
    def active(self) -> bool:
        return self.maps is not None

    def _remap(self, img: np.ndarray, interpolation: int) -> np.ndarray:
        if self.maps is None:
            return img
        return cv2.remap(img, *self.maps, interpolation, borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    def image(self, img: np.ndarray) -> np.ndarray:
        """``(H, W[, C])`` image, bilinear."""
        return self._remap(img, cv2.INTER_LINEAR)

    def depth(self, depth: np.ndarray) -> np.ndarray:
        """``(H, W)`` depth map, nearest neighbour (0 outside the raw image)."""
        return self._remap(depth, cv2.INTER_NEAREST)
