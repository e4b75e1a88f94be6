"""Pinhole camera model used by the renderer: image size and intrinsics ``K``.

Pixel convention: integer pixel coordinates are pixel centres, so the image spans
``u in [-0.5, W - 0.5]`` and a point projects to ``u = fx X / Z + cx``, ``v = fy Y / Z + cy``
(OpenCV camera frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: KITTI-like focal length as a fraction of the image width (Monodepth2's normalised K: fx = 0.58 W).
KITTI_FOCAL_PER_WIDTH = 0.58


@dataclass(frozen=True)
class PinholeCamera:
    """An undistorted pinhole camera.

    Attributes:
        width, height: image size in pixels.
        fx, fy: focal lengths in pixels.
        cx, cy: principal point in pixels (pixel-centre convention).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")

    @property
    def K(self) -> np.ndarray:
        """(3, 3) float64 intrinsics matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def size(self) -> tuple[int, int]:
        """(W, H)."""
        return (self.width, self.height)

    @classmethod
    def default(cls, width: int, height: int,
                focal_per_width: float = KITTI_FOCAL_PER_WIDTH) -> "PinholeCamera":
        """Square pixels, ``fx = fy = focal_per_width * W``, principal point at the image centre
        ``((W - 1) / 2, (H - 1) / 2)``."""
        f = focal_per_width * width
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)


def parse_size(size: str | tuple[int, int]) -> tuple[int, int]:
    """``"416x128"`` or ``(416, 128)`` -> ``(W, H)``; raises ValueError on anything else."""
    if isinstance(size, str):
        parts = size.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"size must look like 'WIDTHxHEIGHT' (e.g. '416x128'), got {size!r}")
        w, h = int(parts[0]), int(parts[1])
    else:
        w, h = (int(v) for v in size)
    if w < 1 or h < 1:
        raise ValueError(f"size must be positive, got {w}x{h}")
    return w, h
