"""Inverse warping (view synthesis): sample a source image at where target pixels land.

For target pixel ``p`` with depth ``D_tgt(p)``: ``X_tgt = D_tgt(p) K^-1 [p, 1]`` (back-projection,
independent of the pose), ``X_src = T_src_tgt X_tgt``, ``p' = pi(K X_src)``, and the warped image is
``I_src(p')`` sampled bilinearly.  In the paper's notation the forward warp
``I'_cur = Pi(D_cur, T_prev_cur, I_prev, K)`` is ``inverse_warp(I_prev, D_cur, T_prev_cur, K)``.

Sampling: ``grid_sample(align_corners=True)`` with ``x_norm = 2 u / (W - 1) - 1``, so normalised
``-1`` and ``+1`` are the centres of the first and last pixels and integer ``u`` reads pixel ``u``
exactly (the identity warp is exact).  A warped pixel is valid only if its target depth is > 0, its
transformed z is > ``eps`` and ``p'`` lies in ``[0, W-1] x [0, H-1]`` (all four bilinear neighbours
exist).  Invalid pixels are zero in the warped image.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from docvo.geometry.camera import pixel_rays, project
from docvo.geometry.validation import broadcast_batch, check_depth, check_image, check_intrinsics, check_pose

#: Points closer than this to the source camera plane (metres) are invalid.
Z_EPS = 1e-3
#: Round-off allowance (pixels) at the image border: samples this far outside are clamped onto the
#: border instead of being rejected, so the identity warp keeps its edge pixels.
EDGE_TOL = 1e-3


@dataclass(frozen=True)
class TargetPoints:
    """Pose-free part of the warp, computed once per target frame.

    Attributes:
        points: ``(B, 3, H*W)`` target-frame 3-D points ``D_tgt K^-1 [u, v, 1]``.
        valid: ``(B, 1, H*W)`` bool, target depth > 0.
        depth: ``(B, 1, H, W)`` the target depth itself (used by occlusion masks).
        H, W: image size.
    """

    points: Tensor
    valid: Tensor
    depth: Tensor
    H: int
    W: int


def unproject_target(depth_tgt: Tensor, K: Tensor) -> TargetPoints:
    """Back-project every target pixel: ``depth_tgt (B, 1, H, W), K (B, 3, 3) -> TargetPoints``.

    Examples:
        >>> K = torch.tensor([[[4.0, 0.0, 2.0], [0.0, 4.0, 1.5], [0.0, 0.0, 1.0]]])
        >>> target = unproject_target(torch.full((1, 1, 4, 5), 2.0), K)
        >>> target.points.shape, bool(target.valid.all()), target.points[0, :, 0].tolist()  # pixel (0, 0)
        (torch.Size([1, 3, 20]), True, [-1.0, -0.75, 2.0])
    """
    B, _, H, W = depth_tgt.shape
    rays = pixel_rays(K, H, W).reshape(B, H * W, 3).transpose(1, 2)  # (B, 3, N)
    d = depth_tgt.reshape(B, 1, H * W)
    return TargetPoints(points=rays * d, valid=d > 0, depth=depth_tgt, H=H, W=W)


def project_to_source(target: TargetPoints, T_src_tgt: Tensor, K: Tensor, eps: float = Z_EPS) -> tuple[Tensor, Tensor, Tensor]:
    """Move target points into the source camera and project them.

    Returns ``uv (B, H, W, 2)`` source pixel coordinates, ``z (B, 1, H, W)`` source-frame depth of the
    transformed points, and ``valid (B, 1, H, W)`` (target depth > 0, ``z > eps``, inside the source).

    Examples:
        A source camera 0.5 m to the left of the target (``T_src_tgt`` moves points by +0.5 m along x) sees
        the wall ``fx t_x / Z = 4 * 0.5 / 2 = 1`` pixel further right: target pixel ``u`` lands on source
        pixel ``u + 1``, and the last column falls outside:

        >>> K = torch.tensor([[[4.0, 0.0, 2.0], [0.0, 4.0, 1.5], [0.0, 0.0, 1.0]]])
        >>> T_src_tgt = torch.eye(4)[None].clone()
        >>> T_src_tgt[0, 0, 3] = 0.5
        >>> uv, z, valid = project_to_source(unproject_target(torch.full((1, 1, 4, 5), 2.0), K), T_src_tgt, K)
        >>> uv[0, 0, :, 0].tolist(), valid[0, 0, 0].tolist(), bool((z == 2.0).all())
        ([1.0, 2.0, 3.0, 4.0, 5.0], [True, True, True, True, False], True)
    """
    B = T_src_tgt.shape[0]
    H, W = target.H, target.W
    R = T_src_tgt[:, :3, :3]
    t = T_src_tgt[:, :3, 3:]
    # K (R X + t) in one pass; K R and K t are 3x3 / 3x1 per batch element.
    p = (K @ R) @ target.points + K @ t  # (B, 3, N)
    z = p[:, 2:3]
    uv = project(p, eps)  # (B, 2, N)
    u, v = uv[:, 0:1], uv[:, 1:2]
    inside = (u >= -EDGE_TOL) & (u <= W - 1 + EDGE_TOL) & (v >= -EDGE_TOL) & (v <= H - 1 + EDGE_TOL)
    valid = target.valid & (z > eps) & inside
    return (
        uv.transpose(1, 2).reshape(B, H, W, 2),
        z.reshape(B, 1, H, W),
        valid.reshape(B, 1, H, W),
    )


def clamp_to_image(uv: Tensor, H: int, W: int) -> Tensor:
    """Clamp ``uv (..., 2)`` onto ``[0, W-1] x [0, H-1]``: valid samples within ``EDGE_TOL`` of the
    border then read the border pixel instead of blending with the zero padding.

    Examples:
        >>> clamp_to_image(torch.tensor([[-0.0004, 2.5], [4.0004, -1.0]]), H=3, W=5).tolist()
        [[0.0, 2.0], [4.0, 0.0]]
    """
    return torch.stack([uv[..., 0].clamp(0, W - 1), uv[..., 1].clamp(0, H - 1)], dim=-1)


def sample_bilinear(image: Tensor, uv: Tensor) -> Tensor:
    """Bilinear samples of ``image (B, C, H, W)`` at pixel coordinates ``uv (B, Ho, Wo, 2)``.

    Out-of-image samples read zeros.  Returns ``(B, C, Ho, Wo)``.

    Examples:
        >>> image = torch.arange(6.0).reshape(1, 1, 2, 3)  # [[0, 1, 2], [3, 4, 5]]
        >>> sample_bilinear(image, torch.tensor([[[[0.5, 0.5], [2.0, 1.0], [3.0, 0.0]]]])).tolist()  # between, on, outside
        [[[[2.0, 5.0, 0.0]]]]
    """
    H, W = image.shape[-2:]
    scale = torch.tensor([2.0 / max(W - 1, 1), 2.0 / max(H - 1, 1)], dtype=uv.dtype, device=uv.device)
    grid = uv * scale - 1
    return F.grid_sample(image, grid, mode="bilinear", padding_mode="zeros", align_corners=True)


def warp_points(image_src: Tensor, target: TargetPoints, T_src_tgt: Tensor, K: Tensor) -> tuple[Tensor, Tensor]:
    """Warp with a precomputed :class:`TargetPoints`: returns ``warped (B, C, H, W)``, ``valid (B, 1, H, W)``.

    Examples:
        The pose-free part once, then one warp per pose (as the optimisers do):

        >>> image = torch.rand(1, 3, 4, 5)
        >>> depth = torch.full((1, 1, 4, 5), 2.0)  # a wall 2 m in front of the target camera
        >>> K = torch.tensor([[4.0, 0.0, 2.0], [0.0, 4.0, 1.5], [0.0, 0.0, 1.0]])
        >>> target = unproject_target(depth, K[None])
        >>> warped, valid = warp_points(image, target, torch.eye(4)[None], K[None])
        >>> bool(valid.all()), torch.allclose(warped, image, atol=1e-6)
        (True, True)
    """
    uv, _, valid = project_to_source(target, T_src_tgt, K)
    warped = sample_bilinear(image_src, clamp_to_image(uv, target.H, target.W)) * valid
    return warped, valid


def inverse_warp(image_src: Tensor, depth_tgt: Tensor, T_src_tgt: Tensor, K: Tensor) -> tuple[Tensor, Tensor]:
    """Synthesise the target view from the source image.

    Args:
        image_src: ``(B, C, H, W)`` source image.
        depth_tgt: ``(B, 1, H, W)`` planar depth of the *target* frame in metres, 0 = invalid.
        T_src_tgt: ``(B, 4, 4)`` transform of target-frame points into the source frame.
        K: ``(3, 3)`` or ``(B, 3, 3)`` intrinsics of both images.

    Returns:
        ``warped (B, C, H, W)`` (zero where invalid) and ``valid (B, 1, H, W)`` bool.

    Examples:
        The identity reproduces the image; a source camera 0.5 m to the left (``T_src_tgt`` moves points
        by +0.5 m along x) shifts it by ``fx t_x / Z = 4 * 0.5 / 2 = 1`` pixel, and the target's last
        column sees outside the source:

        >>> image = torch.rand(1, 3, 4, 5)
        >>> depth = torch.full((1, 1, 4, 5), 2.0)  # a wall 2 m in front of the target camera
        >>> K = torch.tensor([[4.0, 0.0, 2.0], [0.0, 4.0, 1.5], [0.0, 0.0, 1.0]])
        >>> warped, valid = inverse_warp(image, depth, torch.eye(4)[None], K)
        >>> bool(valid.all()), torch.allclose(warped, image, atol=1e-6)
        (True, True)
        >>> T_src_tgt = torch.eye(4)[None].clone()
        >>> T_src_tgt[0, 0, 3] = 0.5
        >>> warped, valid = inverse_warp(image, depth, T_src_tgt, K)
        >>> torch.allclose(warped[..., :-1], image[..., 1:], atol=1e-6), valid[0, 0, 0].tolist()
        (True, [True, True, True, True, False])
    """
    image_src = check_image("image_src", image_src)
    depth_tgt = check_depth("depth_tgt", depth_tgt)
    T_src_tgt = check_pose("T_src_tgt", T_src_tgt)
    B = max(image_src.shape[0], depth_tgt.shape[0], T_src_tgt.shape[0])
    image_src = broadcast_batch("image_src", image_src, B)
    depth_tgt = broadcast_batch("depth_tgt", depth_tgt, B)
    T_src_tgt = broadcast_batch("T_src_tgt", T_src_tgt, B)
    K = check_intrinsics("K", K, B).to(image_src.dtype)
    if image_src.shape[-2:] != depth_tgt.shape[-2:]:
        raise ValueError(
            f"image_src is {tuple(image_src.shape[-2:])} (H, W) but depth_tgt is {tuple(depth_tgt.shape[-2:])}"
        )
    return warp_points(image_src, unproject_target(depth_tgt, K), T_src_tgt, K)
