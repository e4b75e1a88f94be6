"""The read interface shared by rendered sequences in memory and sequences on disk.

See ``docs/INTERFACES.md``: frames are indexed 0..N-1; per-pair ground truth (occlusion, flow)
exists for i >= 1 and relates frame i to frame i-1. Methods return None for data a sequence
does not have (e.g. depth of a real KITTI sequence). ``poses`` are camera-to-world ``T_w_c`` of
the camera that ``image`` shows, re-based so that the first pose is the identity.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np


class Sequence(ABC):
    """A sequence of frames with optional ground truth.

    Attributes:
        K: (3, 3) float64 intrinsics of the left camera at the stored resolution.
        size: (W, H).
        baseline: stereo baseline in metres (right camera at +x of the left), or None.
        meta: dict with seed, parameters, library versions, GL renderer (rendered data) or the
            source paths (real data).
    """

    K: np.ndarray
    size: tuple[int, int]
    baseline: float | None
    meta: dict[str, Any]

    @abstractmethod
    def __len__(self) -> int: ...

    def _check(self, i: int, first: int = 0) -> int:
        n = len(self)
        if not isinstance(i, (int, np.integer)) or not first <= i < n:
            what = "pair index (i >= 1: frame i against frame i-1)" if first else "frame index"
            raise IndexError(f"{what} {i!r} out of range [{first}, {n - 1}]")
        return int(i)

    @abstractmethod
    def image(self, i: int) -> np.ndarray:
        """Left image of frame i: (H, W, 3) float32 RGB in [0, 1]."""

    def image_right(self, i: int) -> np.ndarray | None:
        """Right stereo image of frame i, (H, W, 3) float32 in [0, 1], or None."""
        self._check(i)
        return None

    def depth(self, i: int) -> np.ndarray | None:
        """(H, W) float32 planar depth in metres (0 = no geometry), or None."""
        self._check(i)
        return None

    @property
    def poses(self) -> np.ndarray | None:
        """(N, 4, 4) float64 T_w_c, first pose identity, or None."""
        return None

    def dynamic_mask(self, i: int) -> np.ndarray | None:
        """(H, W) bool, pixels on moving objects, or None."""
        self._check(i)
        return None

    def explainable_mask(self, i: int) -> np.ndarray | None:
        """(H, W) bool, static Lambertian pixels with geometry, or None."""
        self._check(i)
        return None

    def occlusion(self, i: int) -> np.ndarray | None:
        """(H, W) bool for i >= 1: pixels of frame i whose surface is hidden in frame i-1, or None."""
        self._check(i, 1)
        return None

    def flow(self, i: int) -> np.ndarray | None:
        """(H, W, 2) float32 for i >= 1: (u', v') - (u, v), where pixel (u, v) of frame i lands
        in frame i-1; NaN where the pixel has no geometry. None if unknown."""
        self._check(i, 1)
        return None


class InMemorySequence(Sequence):
    """A rendered sequence held in memory (what ``sim.sequence.generate_sequence`` returns).

    Images are kept as uint8 (H, W, 3), exactly as they would be written to disk.
    """

    def __init__(self, K: np.ndarray, size: tuple[int, int], baseline: float | None,
                 meta: dict[str, Any], poses: np.ndarray, images: list[np.ndarray],
                 images_right: list[np.ndarray] | None, depths: list[np.ndarray],
                 dynamic: list[np.ndarray], explainable: list[np.ndarray],
                 occlusions: list[np.ndarray | None], flows: list[np.ndarray | None]) -> None:
        self.K, self.size, self.baseline, self.meta = K, size, baseline, meta
        self._poses = poses
        self.images_uint8, self.images_right_uint8 = images, images_right
        self._depths, self._dynamic, self._explainable = depths, dynamic, explainable
        self._occ, self._flow = occlusions, flows

    def __len__(self) -> int:
        return len(self.images_uint8)

    def image(self, i: int) -> np.ndarray:
        return self.images_uint8[self._check(i)].astype(np.float32) / np.float32(255)

    def image_right(self, i: int) -> np.ndarray | None:
        i = self._check(i)
        if self.images_right_uint8 is None:
            return None
        return self.images_right_uint8[i].astype(np.float32) / np.float32(255)

    def depth(self, i: int) -> np.ndarray:
        return self._depths[self._check(i)]

    @property
    def poses(self) -> np.ndarray:
        return self._poses

    def dynamic_mask(self, i: int) -> np.ndarray:
        return self._dynamic[self._check(i)]

    def explainable_mask(self, i: int) -> np.ndarray:
        return self._explainable[self._check(i)]

    def occlusion(self, i: int) -> np.ndarray:
        return self._occ[self._check(i, 1)]

    def flow(self, i: int) -> np.ndarray:
        return self._flow[self._check(i, 1)]
