"""Data helpers of the reliability suite (imported by name: the test directories are not packages)."""

from __future__ import annotations

import torch

from docvo.geometry import pose_exp
from docvo.testing.analytic import default_intrinsics, render_planes, textured_plane

H, W = 16, 24


def plane_frames(H: int = H, W: int = W, dtype: torch.dtype = torch.float32):
    """Three ray-cast frames of one tilted textured plane, camera moving 5 cm along +x a frame.

    Returns ``images (3,) of (1, 3, H, W)``, ``depths (3,) of (1, 1, H, W)``, ``K (3, 3)`` and the
    ground-truth ``T_prev_cur (1, 4, 4)`` of consecutive frames, all in ``dtype``.
    """
    K = default_intrinsics(H, W)
    planes = textured_plane(0)
    images, depths = [], []
    for k in range(3):
        T_w_c = torch.eye(4, dtype=torch.float64)
        T_w_c[0, 3] = 0.05 * k
        img, d, _ = render_planes(planes, T_w_c, K, H, W)
        images.append(img[None].to(dtype))
        depths.append(d[None].to(dtype))
    T = pose_exp(torch.tensor([[0.0, 0.0, 0.0, 0.05, 0.0, 0.0]], dtype=torch.float64)).to(dtype)
    return images, depths, K.to(dtype), T
