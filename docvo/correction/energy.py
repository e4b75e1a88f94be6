"""The DOC energy: masked, truncated photometric errors of forward and backward inverse warps.

Pure tensor functions over a *prepared* frame (:class:`Frame`: image, depth, explainability and the
pose-free back-projection), so that the optimisation loop only recomputes what the pose changes.

For a warp of source frame ``s`` into target frame ``t`` with ``T_s_t``:
``E_s^t = mean_valid( M_o * M_e * E_pho(Pi(D_t, T_s_t, I_s, K), I_t) )`` (paper, eq. 2-6), the
:func:`warp_term`.  Which warps DOC and DOC+ add, with which poses and weights, is
:mod:`docvo.correction.problem`'s; :func:`doc_energy` evaluates it.  Frames and poses follow
``docs/CONVENTIONS.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import torch
from torch import Tensor

from docvo.correction.config import EnergyTerms
from docvo.correction.masks import occlusion_mask
from docvo.correction.problem import Problem
from docvo.correction.photometric import erode_valid, l1_error, masked_mean, ssim_l1_error, truncation_mask
from docvo.geometry.warp import TargetPoints, clamp_to_image, project_to_source, sample_bilinear, unproject_target


class Frame:
    """One frame prepared for the energy.

    Attributes:
        image: ``(B, C, H, W)``.
        depth: ``(B, 1, H, W)`` metres, 0 = invalid.
        explain: ``(B, 1, H, W)`` explainability ``M_e`` in [0, 1], or None (all ones).
        K: ``(B, 3, 3)`` intrinsics.
        points: back-projection of ``depth`` (pose-free, computed once, on first use).
        image_depth: ``(B, C + 1, H, W)`` image and depth stacked, sampled together in one pass
            (computed on first use).

    ``points`` and ``image_depth`` are built lazily: the fused backend (:mod:`docvo.correction.fused.packing`)
    packs its own layout straight from ``image``, ``depth`` and ``K`` and never needs them, which
    saves their full-image tensors on every call.
    """

    __slots__ = ("image", "depth", "explain", "K", "_points", "_image_depth")

    def __init__(self, image: Tensor, depth: Tensor, explain: Tensor | None, K: Tensor) -> None:
        self.image, self.depth, self.explain, self.K = image, depth, explain, K
        self._points: TargetPoints | None = None
        self._image_depth: Tensor | None = None

    @property
    def points(self) -> TargetPoints:
        if self._points is None:
            self._points = unproject_target(self.depth, self.K)
        return self._points

    @property
    def image_depth(self) -> Tensor:
        if self._image_depth is None:
            self._image_depth = torch.cat([self.image, self.depth], dim=1)
        return self._image_depth


def prepare_frame(image: Tensor, depth: Tensor, K: Tensor, explain: Tensor | None = None) -> Frame:
    """Precompute the pose-free parts of a frame (inputs already checked and broadcast); ``K (B, 3, 3)``."""
    return Frame(image=image, depth=depth, explain=explain, K=K)


@dataclass(frozen=True)
class WarpTerm:
    """Per-pixel pieces of one directional error, for plots and mask studies (all ``(B, 1, H, W)``
    except ``warped``, ``(B, C, H, W)``)."""

    warped: Tensor
    error: Tensor
    valid: Tensor
    occlusion: Tensor
    weight: Tensor
    loss: Tensor  # (B,)


def warp_term(src: Frame, tgt: Frame, T_src_tgt: Tensor, K: Tensor, terms: EnergyTerms) -> WarpTerm:
    """Directional error ``E_src^tgt``: warp ``src`` into ``tgt`` with ``T_src_tgt`` and compare."""
    uv, z_src, valid = project_to_source(tgt.points, T_src_tgt, K)
    sampled = sample_bilinear(src.image_depth, clamp_to_image(uv, tgt.points.H, tgt.points.W))
    C = src.image.shape[1]
    warped = sampled[:, :C]
    if terms.loss == "ssim":
        error = ssim_l1_error(warped, tgt.image)
        valid = erode_valid(valid)
    else:
        error = l1_error(warped, tgt.image)
    with torch.no_grad():
        if terms.occlusion:
            occ = occlusion_mask(
                tgt.depth, sampled[:, C:], z_src, terms.occlusion_form, terms.d_max, terms.occlusion_tol
            )
        else:
            occ = torch.ones_like(valid)
        keep = valid & occ
        if terms.loss == "l1_truncated":
            keep = truncation_mask(error, keep)
        weight = keep.to(error.dtype)
        if terms.explainability and tgt.explain is not None:
            weight = weight * tgt.explain
    return WarpTerm(warped=warped, error=error, valid=valid, occlusion=occ, weight=weight, loss=masked_mean(error, weight, valid))


def doc_energy(problem: Problem, x: Tensor, frames: Sequence[Frame], K: Tensor, terms: EnergyTerms) -> Tensor:
    """The energy ``(B,)`` of ``problem`` (DOC or DOC+, :mod:`docvo.correction.problem`) at the pose
    vectors ``x (B, 6 P)``, over prepared ``frames`` (in the problem's frame order) and ``K (B, 3, 3)``,
    differentiable by autograd."""
    T = problem.warp_transforms(x)  # J x (B, 4, 4)
    losses = [warp_term(frames[w.src], frames[w.tgt], T_w, K, terms).loss for w, T_w in zip(problem.warps, T)]
    return problem.combine(losses)
