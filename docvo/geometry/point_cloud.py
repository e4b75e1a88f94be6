"""Coloured point clouds: one frame's back-projected depth, and a map of many frames moved by their
poses (paper, Fig. 1). :func:`docvo.data.ply.write_ply` writes one, :mod:`docvo.viz.run_plots` draws it.

Every ``stride``-th pixel (in both directions) of each frame with ``0 < depth <= max_depth`` is
back-projected (:func:`docvo.geometry.camera.backproject`, planar depth) and moved into the estimate's world
frame with its ``T_e_c``: ``p_e = T_e_c @ p_c``.  Colours are the pixels' RGB.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch
from numpy.typing import NDArray

from docvo.geometry.camera import backproject


@dataclass(frozen=True)
class PointCloud:
    """``points (M, 3)`` float32 (a camera's or the estimate's world frame) and ``colors (M, 3)`` uint8 RGB."""

    points: NDArray[np.float32]
    colors: NDArray[np.uint8]

    def __len__(self) -> int:
        return len(self.points)


def frame_points(
    image: NDArray[np.float32], depth: NDArray[np.float32], K: NDArray[np.float64], stride: int = 4, max_depth: float = 30.0
) -> PointCloud:
    """Subsampled points of one frame in its own camera frame: ``image (H, W, 3)``, ``depth (H, W)``."""
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    depth = np.asarray(depth)
    K_t = torch.as_tensor(np.asarray(K, dtype=np.float64))[None]
    p_c = backproject(torch.from_numpy(depth.astype(np.float64))[None], K_t)[0].numpy()
    grid = np.zeros(depth.shape, dtype=bool)
    grid[::stride, ::stride] = True
    sel = (depth > 0) & (depth <= max_depth) & grid
    colors = (np.clip(np.asarray(image)[sel], 0, 1) * 255 + 0.5).astype(np.uint8)
    return PointCloud(p_c[sel].astype(np.float32), colors)


def assemble_map(per_frame: Sequence[PointCloud], poses_e_c: NDArray[np.float64]) -> PointCloud:
    """Move frame ``i``'s camera-frame points by ``poses_e_c[i]`` (``p_e = T_e_c p_c``) and join them."""
    if len(per_frame) != len(poses_e_c):
        raise ValueError(f"{len(per_frame)} frames of points but {len(poses_e_c)} poses")
    if not per_frame:
        return PointCloud(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint8))
    T = np.asarray(poses_e_c, dtype=np.float64)
    pts = [(f.points @ T[i, :3, :3].T + T[i, :3, 3]).astype(np.float32) for i, f in enumerate(per_frame)]
    return PointCloud(np.concatenate(pts), np.concatenate([f.colors for f in per_frame]))

