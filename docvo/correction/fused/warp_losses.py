"""The fused kernels' Python side: directional errors of warps and their gradient w.r.t. ``A = K [R | t]``.

The autograd path (:mod:`docvo.correction.energy`) builds about thirty full-image tensors per warp
and iteration (transform, projection, ``grid_sample``, masks, truncation statistics, and their
backward).  Here one kernel pass (:mod:`docvo.correction.fused.kernels`) gives, per warp ``j``, the
loss and ``dE/dA_j = sum_p w_p g_p [X_p; 1]^T``: the derivative autograd computes through the
reference graph, term by term, so the two agree to round-off.

The truncation ``M_std`` needs the mean and std of the kept errors before any pixel can be
weighted: pass 1 computes per pixel the error and ``g_p`` and per row the sums ``n, sum e,
sum e^2`` (float64 accumulators); pass 2 applies the threshold and accumulates the loss and
``dE/dA``.  The untruncated L1 needs pass 1 only.

Scope: CPU tensors, float32 or float64, losses ``"l1"`` and ``"l1_truncated"`` (SSIM needs 3x3
windows and stays on the autograd path).  Per-pixel arithmetic and per-row sums are in the storage
dtype (float32 inputs: float32, the row sums then added in float64; float64 inputs: float64
throughout, which is what the tight equality tests use).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from docvo.correction.config import EnergyTerms
from docvo.correction.fused import kernels  # the kernels exist only where numba does
from docvo.correction.fused.kernels import NUMBA_AVAILABLE, OCCLUSION_COMPENSATED, OCCLUSION_NONE, OCCLUSION_PRINTED
from docvo.correction.fused.packing import FusedFrames
from docvo.geometry.warp import EDGE_TOL, Z_EPS

#: Dtypes the fused kernels handle.
FUSED_DTYPES = (torch.float32, torch.float64)


def fused_unsupported_reason(image: Tensor, terms: EnergyTerms) -> str | None:
    """Why the fused path cannot evaluate this problem, or ``None`` when it can."""
    if not NUMBA_AVAILABLE:
        return "numba is not installed"
    if image.device.type != "cpu":
        return f"tensors are on {image.device} (the fused kernels run on the CPU)"
    if image.dtype not in FUSED_DTYPES:
        return f"dtype {image.dtype} (the fused kernels handle float32 and float64)"
    if terms.loss not in ("l1", "l1_truncated"):
        return f"loss {terms.loss!r} (the fused kernels handle 'l1' and 'l1_truncated')"
    if not 1 <= image.shape[1] <= 3:
        return f"{image.shape[1]} image channels (the fused kernels handle 1 to 3)"
    return None


def kernel_constants(frames: FusedFrames, terms: EnergyTerms) -> np.ndarray:
    """Kernel constants in the storage dtype: ``z_eps, edge_tol, d_max, 1 - tol, 1/C, occlusion code,
    W-1, H-1``, the normalisation factors ``2/(W-1), 2/(H-1)`` and ``(W-1)/2, (H-1)/2`` of
    sample_bilinear/grid_sample, and ``0, 1`` (the kernels' literals)."""
    W, H = frames.W, frames.H
    occ = OCCLUSION_NONE if not terms.occlusion else (OCCLUSION_PRINTED if terms.occlusion_form == "printed" else OCCLUSION_COMPENSATED)
    return np.array(
        [Z_EPS, EDGE_TOL, terms.d_max, 1.0 - terms.occlusion_tol, 1.0 / frames.channels, occ,
         W - 1, H - 1, 2.0 / max(W - 1, 1), 2.0 / max(H - 1, 1), (W - 1) / 2, (H - 1) / 2, 0.0, 1.0],
        dtype=frames.tgt.dtype,
    )


def _projection(A64: np.ndarray, kinv: np.ndarray, dt: np.dtype) -> np.ndarray:
    """``P (J, 3, 4) = [A_{:3} K^-1 | a_3]`` in the storage dtype, for ``A (J, 3, 4)`` float64."""
    return np.concatenate([A64[:, :, :3] @ kinv, A64[:, :, 3:]], -1).astype(dt)


def truncation_thresholds(P: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray],
                          terms: EnergyTerms, c: np.ndarray) -> np.ndarray:
    """``(J,)`` the truncation threshold ``mean + std`` of each warp's kept errors (pass 1,
    :func:`~docvo.correction.fused.kernels.stats_pass`), or ``inf`` for the untruncated L1, in the
    storage dtype."""
    J, H = P.shape[0], frames.H
    dt = c.dtype
    if terms.loss != "l1_truncated":
        return np.full(J, np.inf, dtype=dt)
    src_idx, tgt_idx, _ = jobs
    # masked_mean_std over the kept pixels (population std); mean + std is the threshold.
    acc = np.empty((J * H, 4), dtype=dt)
    kernels.stats_pass(frames.src, frames.tgt, frames.xs, frames.ys, src_idx, tgt_idx, P, c, acc)
    sums = acc.reshape(J, H, 4).sum(1, dtype=np.float64)
    n_keep = np.maximum(sums[:, 1], 1.0)
    mean = sums[:, 2] / n_keep
    # One kept pixel has std 0 by definition (the reference's two-pass sum gives exactly 0); the
    # one-pass E[e^2] - mean^2 would leave round-off, whose square root (~1e-4 e in float32) would
    # push the pixel under its own threshold.
    var = np.where(sums[:, 1] > 1, np.maximum(sums[:, 3] / n_keep - mean * mean, 0.0), 0.0)
    thr = mean + np.sqrt(var)
    # Two kept pixels a < b: mean + std is exactly b, which the reference (float64 statistics,
    # exact here) always drops; the one-pass formula would leave b to round-off.  The mean, strictly
    # between a and b, keeps a and drops b (and drops both when a = b, as mean + std = a then).
    # (A per-row max of the errors would stop the pass from vectorising.)
    return np.where(sums[:, 1] == 2, mean, thr).astype(dt)


#: Upper-triangle positions of the 21 Hessian sums of :func:`~docvo.correction.fused.kernels.normal_pass`.
_TRIU = np.triu_indices(6)


def warp_thresholds(A: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray],
                    terms: EnergyTerms) -> np.ndarray:
    """:func:`truncation_thresholds` of the warps ``A = K [R | t] (J, 3, 4)`` float64."""
    return _warp_inputs(A, frames, jobs, terms)[4]


def _warp_inputs(A: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray], terms: EnergyTerms,
                 thresholds: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What every pass over the warps ``A (J, 3, 4)`` needs: the explainability planes (plane 0 where
    the mask is switched off), the kernel constants, each warp's ``K^-1``, ``P`` and the truncation
    thresholds (``thresholds`` where the caller has them)."""
    J = A.shape[0]
    expl_idx = jobs[2] if terms.explainability else np.zeros_like(jobs[2])
    c = kernel_constants(frames, terms)
    # warps are pair-major over the batch (FusedObjective's jobs): warp j belongs to element j % B
    kinv = frames.kinv[np.arange(J) % frames.kinv.shape[0]]
    P = _projection(np.asarray(A, dtype=np.float64), kinv, c.dtype)
    thr = truncation_thresholds(P, frames, jobs, terms, c) if thresholds is None else thresholds
    return expl_idx, c, kinv, P, thr


def fused_normal_equations(
    A: np.ndarray, K: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray], terms: EnergyTerms,
    eps: float, thresholds: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """IRLS normal equations of ``J`` warps in a left increment ``delta = (rho, phi)`` of each warp's
    ``T_src_tgt`` (``q -> q + rho + phi x q``): ``H (J, 6, 6)`` and ``g (J, 6)`` float64, the
    weight ``omega_c = w / (C n max(|e_c|, eps))`` of
    :func:`docvo.correction.gauss_newton.normal_equations_A` (``n`` = valid pixels).  One pass of
    :func:`~docvo.correction.fused.kernels.normal_pass` after the truncation statistics: warp, masks,
    threshold, weights, Jacobian and sums, with no per-pixel array.

    ``A (J, 3, 4) = K [R | t]`` and ``K (J, 3, 3)`` of each warp (float64), the rest as
    :func:`fused_warp_losses`.
    """
    J, H = A.shape[0], frames.H
    src_idx, tgt_idx, _ = jobs
    expl_idx, c, kinv, P, thr = _warp_inputs(A, frames, jobs, terms, thresholds)
    dt = c.dtype
    Kq = np.concatenate([np.asarray(K, dtype=np.float64).reshape(J, 9), kinv.reshape(J, 9)], -1).astype(dt)
    acc = np.empty((J * H, 28), dtype=dt)
    kernels.normal_pass(frames.src, frames.tgt, frames.explain, frames.xs, frames.ys, src_idx, tgt_idx, expl_idx, P, Kq, c,
                        thr, dt.type(eps), acc)
    rows = acc.reshape(J, H, 28).sum(1, dtype=np.float64)
    scale = 1.0 / (frames.channels * np.maximum(rows[:, 0], 1.0))
    Hd = np.zeros((J, 6, 6))
    Hd[:, _TRIU[0], _TRIU[1]] = rows[:, 1:22] * scale[:, None]
    Hd = Hd + np.triu(Hd, 1).transpose(0, 2, 1)
    return Hd, rows[:, 22:] * scale[:, None]


def fused_warp_losses(
    A: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray], terms: EnergyTerms,
    thresholds: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Directional errors of ``J`` warps and their gradients w.r.t. ``A = K [R | t]``.

    Args:
        A: ``(J, 3, 4)`` projection matrices of the warps (source <- target); the kernels use them
            in the storage dtype of ``frames``.
        frames: the problem's :class:`FusedFrames`.
        jobs: ``(J,)`` int64 planes of each warp's source frame, target frame and target
            explainability mask (0 = none).
        terms: the energy's terms (loss ``"l1"`` or ``"l1_truncated"``).
        thresholds: ``(J,)`` the warps' truncation thresholds (:func:`warp_thresholds`) where the
            caller has them; computed here otherwise.

    Returns:
        ``loss (J,)`` (``sum(w e) / count(valid)``, as :func:`docvo.correction.energy.warp_term`) and
        ``dloss/dA (J, 3, 4)``, both float64.
    """
    J = A.shape[0]
    H = frames.H
    src_idx, tgt_idx, _ = jobs
    expl_idx, c, kinv, P, thr = _warp_inputs(A, frames, jobs, terms, thresholds)
    dt = c.dtype
    A64 = np.asarray(A, dtype=np.float64)
    acc = np.empty((J * H, 11), dtype=dt)
    kernels.accumulate_pass(frames.src, frames.tgt, frames.explain, frames.xs, frames.ys, src_idx, tgt_idx, expl_idx, P, c, thr, acc)
    rows = acc.reshape(J, H, 11).astype(np.float64)
    n_valid = np.maximum(rows[:, :, 0].sum(1), 1.0)
    loss = rows[:, :, 1].sum(1) / n_valid
    # dE/dM_k = sum_p w g_k d [x, y, 1] (the y factor per row), dE/dA_{k,:3} = dE/dM_k K^-T.
    s = rows[:, :, 2:].reshape(J, H, 3, 3)  # (.., k, [sum g d x, sum g d, sum g])
    y = np.arange(H, dtype=np.float64)
    dM = np.stack([s[..., 0].sum(1), (s[..., 1] * y[None, :, None]).sum(1), s[..., 1].sum(1)], -1)  # (J, 3, 3)
    grad = np.concatenate([dM @ kinv.transpose(0, 2, 1), s[..., 2].sum(1)[..., None]], -1)
    return _nan_where_nonfinite(loss, A64), grad / n_valid[:, None, None]


def _nan_where_nonfinite(loss: np.ndarray, A64: np.ndarray) -> np.ndarray:
    """``loss (J,)`` with NaN for each warp whose ``A`` has a non-finite entry: such a pose has a
    non-finite energy (as in the reference, where NaN coordinates reach grid_sample), not a
    silently empty one."""
    loss[~np.isfinite(A64).reshape(A64.shape[0], -1).all(1)] = np.nan
    return loss


def fused_warp_loss_values(
    A: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray], terms: EnergyTerms,
    thresholds: np.ndarray | None = None,
) -> np.ndarray:
    """``loss (J,)`` float64 of :func:`fused_warp_losses` without its gradient, from one pass of
    :func:`~docvo.correction.fused.kernels.loss_pass` (the energy of a Gauss-Newton / LM candidate).
    Arguments as :func:`fused_warp_losses`."""
    J, H = A.shape[0], frames.H
    src_idx, tgt_idx, _ = jobs
    expl_idx, c, _, P, thr = _warp_inputs(A, frames, jobs, terms, thresholds)
    acc = np.empty((J * H, 2), dtype=c.dtype)
    kernels.loss_pass(frames.src, frames.tgt, frames.explain, frames.xs, frames.ys, src_idx, tgt_idx, expl_idx, P, c, thr, acc)
    rows = acc.reshape(J, H, 2).astype(np.float64)
    loss = rows[:, :, 1].sum(1) / np.maximum(rows[:, :, 0].sum(1), 1.0)
    return _nan_where_nonfinite(loss, np.asarray(A, dtype=np.float64))


def fused_valid_counts(depth: Tensor, K: Tensor, T_src_tgt: Tensor, stride: int = 1) -> Tensor:
    """Valid-pixel counts of warps, as ``project_to_source(unproject_target(depth, K), T, K)[2]``
    summed per batch element, by one kernel (no per-pixel tensors): ``depth (B, 1, H, W)``,
    ``K (B, 3, 3)``, ``T_src_tgt (B, 4, 4)`` -> ``(B,)`` int64.  CPU, float32/float64.  Counts may
    differ from the tensor path's by pixels within round-off of the image border.

    ``stride > 1`` counts only pixels ``(u, v)`` with ``u % stride == v % stride == 0`` (the
    kernel's cost falls by ``stride^2``; the image bounds stay those of the full image).  The
    kernel runs the batch elements in parallel: stack several warps into one call.
    """
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    B, _, H, W = depth.shape
    dt = np.float32 if depth.dtype == torch.float32 else np.float64
    kinv = np.linalg.inv(K.detach().to(torch.float64).numpy())
    A = K.detach().to(torch.float64).numpy() @ T_src_tgt.detach().to(torch.float64).numpy()[:, :3, :]
    P = np.concatenate([A[:, :, :3] @ kinv, A[:, :, 3:]], -1).astype(dt)
    c = np.array([Z_EPS, EDGE_TOL, 0, 0, 0, 0, W - 1, H - 1, 0, 0, 0, 0, 0.0, 1.0], dtype=dt)
    d = np.ascontiguousarray(depth.detach()[:, 0, ::stride, ::stride].numpy())
    out = np.zeros(B, dtype=np.int64)
    kernels.count_valid_kernel(d, np.arange(0, W, stride, dtype=dt), np.arange(0, H, stride, dtype=dt), P, c, out)
    return torch.from_numpy(out)
