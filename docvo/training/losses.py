"""Training losses: Monodepth2-style photometric reprojection with the paper's explainability mask.

For target frame ``cur`` with predicted depth ``D`` and sources ``S`` (``prev``, ``next`` with the
Pose-CNN's relative poses; the right image with the rig transform ``T_right_left``, translation
``(-b, 0, 0)``, which fixes the metric scale), at every scale ``s``:

1. ``D_s``: scale ``s``'s disparity upsampled (bilinear) to full resolution and converted to depth
   (Monodepth2's "full-resolution multi-scale" loss);
2. per source, ``E_src = 0.85 (1 - SSIM)/2 + 0.15 L1`` between ``cur`` and
   ``inverse_warp(I_src, D_s, T_src_cur, K)``;
3. **per-pixel minimum over the temporal sources** (Monodepth2's occlusion handling), over those
   whose warp is valid at that pixel; pixels with no valid source are left out entirely.  The
   stereo source is **not** part of that minimum but a term of its own, averaged with the temporal
   one: with Monodepth2's minimum over all three sources, a tiny CPU schedule settled on depth and
   Pose-CNN translation both ~0.11x the truth (a consistent monocular scale, with the stereo warp
   simply never selected), metric AbsRel 0.89; a separate stereo term anchors the metric scale;
4. weighted by the upsampled explainability mask ``M_e`` of scale ``s`` (SfM-Learner), with
   SfM-Learner's regulariser ``-log M_e`` (cross-entropy towards 1) so that the mask does not collapse;
5. edge-aware smoothness of the mean-normalised disparity at scale ``s``'s own resolution, with
   weight ``smooth_weight / 2^s``.

Terms are averaged over scales.  The supervised option adds L1 log-depth against the renderer's
depth (pixels with ground truth > 0) and L1 between predicted and true ``(r, t)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from docvo.geometry.se3 import pose_inverse, pose_log
from docvo.networks.depth_net import DepthOutput, disp_to_depth
from docvo.correction.photometric import masked_mean, ssim_l1_error
from docvo.geometry.warp import inverse_warp

#: Error assigned to invalid source pixels before the minimum (above any real SSIM + L1 error).
INVALID_ERROR = 10.0


@dataclass
class LossTerms:
    """Scalar loss terms of one batch; ``total`` is the one that is optimised."""

    total: Tensor
    photometric: Tensor
    smoothness: Tensor
    explain_reg: Tensor
    depth_sup: Tensor
    pose_sup: Tensor

    def as_floats(self) -> dict[str, float]:
        """Detached Python floats, for logging."""
        return {k: float(v.detach()) for k, v in self.__dict__.items()}


def stereo_transform(baseline: Tensor) -> Tensor:
    """``T_right_left (B, 4, 4)``: left-camera points into the right camera at ``+x``, translation ``(-b, 0, 0)``."""
    T = torch.eye(4, dtype=baseline.dtype, device=baseline.device).repeat(baseline.shape[0], 1, 1)
    T[:, 0, 3] = -baseline
    return T


def min_reprojection_error(
    target: Tensor, sources: list[tuple[Tensor, Tensor, Tensor]], depth: Tensor, K: Tensor, ssim_weight: float
) -> tuple[Tensor, Tensor]:
    """Per-pixel minimum photometric error over the sources.

    Args:
        target: ``(B, 3, H, W)`` target image.
        sources: ``(image_src (B,3,H,W), T_src_tgt (B,4,4), use (B,) bool)`` per source; ``use`` drops a
            source for some samples (for example the stereo partner of a sequence without one).
        depth: ``(B, 1, H, W)`` target depth in metres.
        K: ``(B, 3, 3)`` intrinsics.

    Returns:
        ``error (B, 1, H, W)`` the minimum over valid sources and ``valid (B, 1, H, W)`` (some source valid).
    """
    errors, valids = [], []
    for image_src, T_src_tgt, use in sources:
        warped, valid = inverse_warp(image_src, depth, T_src_tgt, K)
        valid = valid & use[:, None, None, None]
        err = ssim_l1_error(warped, target, ssim_weight)
        errors.append(torch.where(valid, err, torch.full_like(err, INVALID_ERROR)))
        valids.append(valid)
    error = torch.cat(errors, dim=1).min(dim=1, keepdim=True).values
    valid = torch.cat(valids, dim=1).any(dim=1, keepdim=True)
    return torch.where(valid, error, torch.zeros_like(error)), valid


def smoothness_loss(disp: Tensor, image: Tensor) -> Tensor:
    """Monodepth2's edge-aware smoothness of ``disp / mean(disp)``: ``disp (B,1,h,w)``, ``image (B,3,h,w)``."""
    d = disp / (disp.mean(dim=(2, 3), keepdim=True) + 1e-7)
    dx = (d[..., :, :-1] - d[..., :, 1:]).abs()
    dy = (d[..., :-1, :] - d[..., 1:, :]).abs()
    ix = (image[..., :, :-1] - image[..., :, 1:]).abs().mean(1, keepdim=True)
    iy = (image[..., :-1, :] - image[..., 1:, :]).abs().mean(1, keepdim=True)
    return (dx * torch.exp(-ix)).mean() + (dy * torch.exp(-iy)).mean()


def explainability_regulariser(mask: Tensor) -> Tensor:
    """SfM-Learner's regulariser: binary cross-entropy of ``mask`` towards 1, i.e. ``mean(-log mask)``."""
    return -torch.log(mask.clamp_min(1e-6)).mean()


def depth_supervision(depth: Tensor, depth_gt: Tensor, use: Tensor) -> Tensor:
    """Mean ``|log depth - log depth_gt|`` over pixels with ground truth > 0 of the samples in ``use (B,)``."""
    valid = (depth_gt > 0) & use[:, None, None, None]
    err = (depth.clamp_min(1e-6).log() - depth_gt.clamp_min(1e-6).log()).abs()
    return (err * valid).sum() / valid.sum().clamp_min(1)


def pose_supervision(xi: Tensor, T_gt: Tensor, use: Tensor) -> Tensor:
    """Mean L1 between predicted ``xi (B, 6)`` and ``pose_log(T_gt)`` over the samples in ``use (B,)``."""
    err = (xi - pose_log(T_gt.to(xi.dtype))).abs().mean(dim=1)
    return (err * use).sum() / use.sum().clamp_min(1)


def training_loss(
    batch: dict[str, Tensor],
    depth_out: DepthOutput,
    xi_prev_cur: Tensor,
    xi_cur_next: Tensor,
    T_prev_cur: Tensor,
    T_cur_next: Tensor,
    *,
    min_depth: float,
    max_depth: float,
    use_stereo: bool,
    ssim_weight: float,
    smooth_weight: float,
    explain_reg_weight: float,
    supervised: bool,
    depth_sup_weight: float,
    pose_sup_weight: float,
) -> LossTerms:
    """All loss terms of one batch (see the module docstring).

    Args:
        batch: a collated :class:`docvo.training.dataset.FrameTriplets` batch.
        depth_out: Depth-CNN outputs for ``batch["cur"]``.
        xi_prev_cur, xi_cur_next: ``(B, 6)`` Pose-CNN outputs for ``(prev, cur)`` and ``(cur, next)``.
        T_prev_cur, T_cur_next: ``(B, 4, 4)`` their transforms (``pose_exp`` of the above).
    """
    cur, K = batch["cur"], batch["K"]
    B, _, H, W = cur.shape
    always = torch.ones(B, dtype=torch.bool, device=cur.device)
    temporal = [(batch["prev"], T_prev_cur, always), (batch["next"], pose_inverse(T_cur_next), always)]
    stereo = [(batch["right"], stereo_transform(batch["baseline"]), batch["has_right"])] if use_stereo else []
    zero = cur.new_zeros(())
    photo, smooth, reg, dsup = zero, zero, zero, zero
    n = len(depth_out.disparity)
    for s, (disp, explain) in enumerate(zip(depth_out.disparity, depth_out.explainability)):
        disp_full = disp if disp.shape[-2:] == (H, W) else F.interpolate(disp, (H, W), mode="bilinear", align_corners=False)
        depth = disp_to_depth(disp_full, min_depth, max_depth)
        m = explain if explain.shape[-2:] == (H, W) else F.interpolate(explain, (H, W), mode="bilinear", align_corners=False)
        terms = []
        for sources in (temporal, stereo) if stereo else (temporal,):
            error, valid = min_reprojection_error(cur, sources, depth, K, ssim_weight)
            terms.append(masked_mean(error, m * valid, valid).mean())
        photo = photo + sum(terms) / len(terms)
        reg = reg + explainability_regulariser(explain)
        image_s = cur if disp.shape[-2:] == (H, W) else F.interpolate(cur, disp.shape[-2:], mode="area")
        smooth = smooth + smoothness_loss(disp, image_s) / 2**s
        if supervised:
            dsup = dsup + depth_supervision(depth, batch["depth"], batch["has_depth"])
    photo, smooth, reg, dsup = photo / n, smooth / n, reg / n, dsup / n
    psup = zero
    if supervised:
        use = batch["has_pose"].to(cur.dtype)
        psup = 0.5 * (pose_supervision(xi_prev_cur, batch["T_prev_cur"], use) + pose_supervision(xi_cur_next, batch["T_cur_next"], use))
    total = photo + smooth_weight * smooth + explain_reg_weight * reg + depth_sup_weight * dsup + pose_sup_weight * psup
    return LossTerms(total=total, photometric=photo, smoothness=smooth, explain_reg=reg, depth_sup=dsup, pose_sup=psup)
