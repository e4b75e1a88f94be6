"""A rendered sequence held in memory (what ``sim.sequence.generate_sequence`` returns).

It has the members of docvo's sequence interface (``docvo.data.sequence.GroundTruthSequence``,
described once there and in ``docs/INTERFACES.md``; ``sim`` never imports ``docvo``, the match is
structural): frames are indexed 0..N-1; per-pair ground truth (occlusion, flow) exists for i >= 1
and relates frame i to frame i-1. ``poses`` are camera-to-world ``T_w_c`` of the left camera,
re-based so that the first pose is the identity.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class InMemorySequence:
    """A rendered sequence held in memory; images are kept as uint8 (H, W, 3), exactly as they would
    be written to disk.

    Attributes:
        K: (3, 3) float64 intrinsics of the left camera at the stored resolution.
        size: (W, H).
        baseline: stereo baseline in metres (right camera at +x of the left), or None.
        meta: seed, parameters, library versions, GL renderer.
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

    def _check(self, i: int, first: int = 0) -> int:
        """``i`` as an int in ``[first, N)`` (``first = 1`` for the per-pair queries), else IndexError."""
        n = len(self)
        if not isinstance(i, (int, np.integer)) or not first <= i < n:
            what = "pair index (i >= 1: frame i against frame i-1)" if first else "frame index"
            raise IndexError(f"{what} {i!r} out of range [{first}, {n - 1}]")
        return int(i)

    def image(self, i: int) -> np.ndarray:
        """Left image of frame i: (H, W, 3) float32 RGB in [0, 1]."""
        return self.images_uint8[self._check(i)].astype(np.float32) / np.float32(255)

    def image_right(self, i: int) -> np.ndarray | None:
        """Right stereo image of frame i, (H, W, 3) float32 in [0, 1], or None (monocular)."""
        i = self._check(i)
        if self.images_right_uint8 is None:
            return None
        return self.images_right_uint8[i].astype(np.float32) / np.float32(255)

    def depth(self, i: int) -> np.ndarray:
        """(H, W) float32 planar depth in metres (0 = no geometry)."""
        return self._depths[self._check(i)]

    @property
    def poses(self) -> np.ndarray:
        """(N, 4, 4) float64 T_w_c, first pose identity."""
        return self._poses

    def dynamic_mask(self, i: int) -> np.ndarray:
        """(H, W) bool, pixels on moving objects."""
        return self._dynamic[self._check(i)]

    def explainable_mask(self, i: int) -> np.ndarray:
        """(H, W) bool, static Lambertian pixels with geometry."""
        return self._explainable[self._check(i)]

    def occlusion(self, i: int) -> np.ndarray:
        """(H, W) bool for i >= 1: pixels of frame i whose surface is hidden in frame i-1."""
        return self._occ[self._check(i, 1)]

    def flow(self, i: int) -> np.ndarray:
        """(H, W, 2) float32 for i >= 1: (u', v') - (u, v), where pixel (u, v) of frame i lands in
        frame i-1; NaN where the pixel has no geometry."""
        return self._flow[self._check(i, 1)]
