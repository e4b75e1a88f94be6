"""Pinhole camera: pixel grids, back-projection, projection and intrinsics scaling.

Conventions: OpenCV camera frame (x right, y down, z forward); ``K`` is 3x3 in pixels for the image's
own resolution; integer pixel coordinates ``(u, v)`` are pixel *centres*, ``u = fx X / Z + cx``.
Depth is planar z in metres.
"""

from __future__ import annotations

import torch
from torch import Tensor


def pixel_grid(H: int, W: int, dtype: torch.dtype = torch.float32, device: torch.device | str | None = None) -> Tensor:
    """``(H, W, 2)`` tensor of pixel-centre coordinates ``(u, v)``: ``grid[v, u] = (u, v)``.

    Examples:
        >>> pixel_grid(2, 3)[1, 2].tolist()  # row v = 1, column u = 2
        [2.0, 1.0]
    """
    v, u = torch.meshgrid(
        torch.arange(H, dtype=dtype, device=device), torch.arange(W, dtype=dtype, device=device), indexing="ij"
    )
    return torch.stack([u, v], dim=-1)


def pixel_rays(K: Tensor, H: int, W: int) -> Tensor:
    """Rays ``K^-1 [u, v, 1]^T`` with unit z for every pixel: ``K (B, 3, 3) -> (B, H, W, 3)``.

    Examples:
        >>> K = torch.tensor([[[2.0, 0.0, 1.0], [0.0, 2.0, 1.0], [0.0, 0.0, 1.0]]])
        >>> pixel_rays(K, 3, 3)[0, 1, 1].tolist(), pixel_rays(K, 3, 3)[0, 0, 0].tolist()  # principal point, corner
        ([0.0, 0.0, 1.0], [-0.5, -0.5, 1.0])
    """
    uv = pixel_grid(H, W, dtype=K.dtype, device=K.device)
    uv1 = torch.cat([uv, torch.ones_like(uv[..., :1])], dim=-1)  # (H, W, 3)
    K_inv = torch.linalg.inv(K)
    return torch.einsum("bij,hwj->bhwi", K_inv, uv1)


def backproject(depth: Tensor, K: Tensor) -> Tensor:
    """3-D points of every pixel in the camera frame: ``depth (B, H, W), K (B, 3, 3) -> (B, H, W, 3)``.

    The returned points have ``z == depth`` (planar depth), so pixels with depth 0 map to the origin.

    Examples:
        >>> K = torch.tensor([[[2.0, 0.0, 1.0], [0.0, 2.0, 1.0], [0.0, 0.0, 1.0]]])
        >>> backproject(torch.full((1, 3, 3), 2.0), K)[0, 0, 0].tolist()  # pixel (0, 0) at 2 m
        [-1.0, -1.0, 2.0]
    """
    B, H, W = depth.shape
    return pixel_rays(K, H, W) * depth[..., None]


def project(p: Tensor, eps: float) -> Tensor:
    """Pixel coordinates of homogeneous image points: ``p (B, 3, N) = K X`` for camera-frame points
    ``X`` -> ``uv (B, 2, N) = p_{:2} / max(p_2, eps)``.

    The division uses ``max(z, eps)`` so that points on or behind the camera plane stay finite;
    callers reject them by their ``z = p_2``.  The one projection of the correction's tensor paths
    (:func:`docvo.geometry.warp.project_to_source`, the Gauss-Newton linearisation).

    Examples:
        >>> project(torch.tensor([[[4.0], [2.0], [2.0]]]), eps=1e-6).tolist()  # K X = (4, 2, 2) -> (u, v) = (2, 1)
        [[[2.0], [1.0]]]
    """
    return p[:, :2] / p[:, 2:3].clamp_min(eps)


def scale_intrinsics(K: Tensor, sx: float, sy: float) -> Tensor:
    """Intrinsics of an image resized by ``(sx, sy)`` (new size / old size).

    Pixel centres are at integers, so the image's outer edge is at ``-0.5`` and ``W - 0.5``; resizing
    maps edges to edges: ``u' = (u + 0.5) sx - 0.5``.  Hence ``fx' = sx fx`` and
    ``cx' = (cx + 0.5) sx - 0.5`` (likewise for y).  This matches ``cv2.resize`` and
    ``F.interpolate(align_corners=False)``.

    Examples:
        Halving a 64 x 48 image: the focal lengths halve and the centre stays the centre:

        >>> K = torch.tensor([[100.0, 0.0, 31.5], [0.0, 100.0, 23.5], [0.0, 0.0, 1.0]])
        >>> scale_intrinsics(K, 0.5, 0.5).tolist()
        [[50.0, 0.0, 15.5], [0.0, 50.0, 11.5], [0.0, 0.0, 1.0]]
    """
    if not (0 < sx < float("inf") and 0 < sy < float("inf")):
        raise ValueError(f"scale_intrinsics: scale factors must be positive and finite, got sx={sx}, sy={sy}")
    S = torch.tensor([[sx, 0.0, 0.5 * sx - 0.5], [0.0, sy, 0.5 * sy - 0.5], [0.0, 0.0, 1.0]], dtype=K.dtype, device=K.device)
    return S @ K
