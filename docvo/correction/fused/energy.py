"""Fused CPU path of the DOC energy: one per-pixel kernel gives the energy and its exact gradient.

The autograd path (:mod:`docvo.correction.energy`) builds about thirty full-image tensors per warp and
iteration (transform, projection, ``grid_sample``, masks, truncation statistics, and their
backward).  Here one numba kernel per warp and pass does, for every target pixel ``p``:

``p' = A [X_p; 1]`` with ``A = K [R | t]`` (3x4, per warp), ``u = p'_0 / p'_2``, ``v = p'_1 / p'_2``,
validity, bilinear samples of the source image and depth (four neighbours, zero padding, exactly
as ``grid_sample(align_corners=True)`` reads them after :func:`docvo.geometry.warp.clamp_to_image`), the L1
error, the occlusion mask and, for the gradient, the exact derivative of the bilinear patch,

``dI/du = (1 - a_y)(I_01 - I_00) + a_y (I_11 - I_10)`` (likewise ``dI/dv``),

chained through the clamp (zero gradient unless ``0 < u < W-1``, as ``torch.clamp``'s), the normalisation round trip and
the perspective division to ``g_p = dE/dp'``, and accumulated as ``dE/dA = sum_p w_p g_p [X_p; 1]^T``.
That is the derivative autograd computes through the reference graph, term by term, so the two
agree to round-off.  ``dE/dA`` is handed back to PyTorch by a custom :class:`torch.autograd.Function`,
and autograd carries it on through ``K [R | t]``, :func:`~docvo.geometry.se3.pose_exp`,
:func:`~docvo.geometry.se3.pose_inverse` and the DOC+ composition on the tiny ``4x4`` tensors, so the
paper's ``(r, t)`` parametrisation and its exact Taylor branches are kept unchanged.

The truncation ``M_std`` needs the mean and std of the kept errors before any pixel can be
weighted: pass 1 computes per pixel the error and ``g_p`` and per row the sums ``n, sum e,
sum e^2`` (float64 accumulators); pass 2 applies the threshold and accumulates the loss and
``dE/dA``.  The untruncated L1 needs pass 1 only.

Scope: CPU tensors, float32 or float64, losses ``"l1"`` and ``"l1_truncated"`` (SSIM needs 3x3
windows and stays on the autograd path).  Per-pixel arithmetic and per-row sums are in the storage
dtype (float32 inputs: float32, the row sums then added in float64; float64 inputs: float64
throughout, which is what the tight equality tests use).  Frames shared by a batch of hypotheses
(batch-1 inputs broadcast against ``B`` poses) are stored once; :class:`FusedFrames` is packed by one
kernel straight from the images, depths and ``K`` (the autograd path's back-projection tensors are
never built).  Kernels are compiled at first use and cached on disk (``cache=True``).

For the correction loop itself, :func:`fused_pair_energy_grad` / :func:`fused_triplet_energy_grad`
give the energy and its gradient w.r.t. the pose vectors with the pose chain differentiated by hand
in numpy, and :func:`fused_adam` is ``torch.optim.Adam``'s iteration in numpy: no torch graph, no
``autograd.Function`` and no optimiser object per iteration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import torch
from torch import Tensor

from docvo.correction.energy import EnergyTerms, Frame
from docvo.geometry.so3 import _SMALL_ANGLE
from docvo.geometry.se3 import pose_exp, pose_inverse
from docvo.geometry.warp import EDGE_TOL, Z_EPS

try:  # numba is a runtime dependency; without it the autograd path is used.
    import numba
    from numba import njit, prange

    from docvo.correction.fused.vector_width import wide_vectors

    NUMBA_AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    NUMBA_AVAILABLE = False

#: Dtypes the fused kernels handle.
FUSED_DTYPES = (torch.float32, torch.float64)
#: Occlusion codes of the kernel.
_OCC_NONE, _OCC_PRINTED, _OCC_COMPENSATED = 0, 1, 2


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


if NUMBA_AVAILABLE:
    # Arithmetic and per-row sums are in the storage dtype (float32 inputs: 16 AVX-512 lanes instead
    # of 8; the rows are then summed in float64).  Every literal comes from ``c`` in that dtype, as a
    # Python float literal would promote the whole pixel to float64.  "reassoc" lets LLVM vectorise
    # the row loops (sums; gathers for the bilinear taps), "contract" lets it fuse multiply-adds.
    # Both change round-off only, except exactly at the kinks of the energy (sample positions on
    # integer pixel coordinates, e.g. the identity pose), where the two paths may take different
    # one-sided derivatives.  NaN/inf semantics stay IEEE (no "nnan"/"ninf").  error_model="numpy":
    # no ZeroDivisionError branch in the loops (a division by zero gives inf, as in torch).
    _FASTMATH = {"reassoc", "nsz", "contract"}

    @njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
    def _pixel(x, xv, sf, Wp, tp, y, r, c):  # pragma: no cover - compiled
        """One target pixel of one warp, branch-free, so that the row loops vectorise (gathers).

        ``x`` the column and ``xv`` its coordinate, ``sf`` the padded source plane, ``Wp = W + 1``,
        ``tp (4, H, W)`` the target planes (depth, image), ``y`` the row, ``r`` the row's 9 projection
        constants of :func:`_row_pose`, ``c`` the 14 constants of :func:`_constants` (all in the
        storage dtype).  The target point is ``X = d K^-1 [x, y, 1]``, so
        ``p' = A [X; 1] = d (M [x, y, 1]) + a_3`` with ``M = A_{:3} K^-1``: per pixel one product and
        sum per coordinate instead of loading ``X``.  Returns ``(valid, keep, e, q0, q1, q2, d)``:
        validity, ``valid & occlusion mask``, the L1 error, ``g = de/dp'`` (unweighted) and the depth.
        """
        m0, r0, a03, m1, r1, a13, m2, r2, a23 = r
        z_eps, edge_tol, d_max, omt, inv_c, occ_mode, wm1, hm1, sx, sy, hx, hy, zero, one = c
        d = tp[0, y, x]
        p0 = d * (m0 * xv + r0) + a03
        p1 = d * (m1 * xv + r1) + a13
        z = d * (m2 * xv + r2) + a23
        zpos = z > z_eps
        zs = z if zpos else one
        iz = one / zs
        u = p0 * iz
        v = p1 * iz
        valid = (d > zero) & zpos & (u >= -edge_tol) & (u <= wm1 + edge_tol) & (v >= -edge_tol) & (v <= hm1 + edge_tol)
        # clamp_to_image, then sample_bilinear's normalisation and grid_sample's unnormalisation.
        xs = (min(max(u, zero), wm1) * sx - one + one) * hx
        ys = (min(max(v, zero), hm1) * sy - one + one) * hy
        xf = np.floor(xs)
        yf = np.floor(ys)
        ax = xs - xf
        ay = ys - yf
        bx = one - ax
        by = one - ay
        w00 = by * bx
        w01 = by * ax
        w10 = ay * bx
        w11 = ay * ax
        # Source planes carry one zero column and row: grid_sample's zero padding.
        k0 = (np.int64(yf) * Wp + np.int64(xf)) * 4
        k1 = k0 + Wp * 4
        e = zero
        dxs = zero
        dys = zero
        for ch in range(3):
            i00 = sf[k0 + ch]
            i01 = sf[k0 + 4 + ch]
            i10 = sf[k1 + ch]
            i11 = sf[k1 + 4 + ch]
            diff = i00 * w00 + i01 * w01 + i10 * w10 + i11 * w11 - tp[1 + ch, y, x]
            sg = (one if diff > zero else zero) - (one if diff < zero else zero)  # d|diff|/d diff, sign(0) = 0
            e += abs(diff)
            dxs += sg * ((i01 - i00) * by + (i11 - i10) * ay)
            dys += sg * ((i10 - i00) * bx + (i11 - i01) * ax)
        e *= inv_c
        sd = sf[k0 + 3] * w00 + sf[k0 + 7] * w01 + sf[k1 + 3] * w10 + sf[k1 + 7] * w11
        ref = d if occ_mode == one else z
        keep = valid & ((occ_mode == zero) | (sd > ref * omt) | (d > d_max))
        # Through the clamp (torch.clamp's gradient is 0 on and beyond the bounds), then the
        # perspective division.
        gu = dxs * (inv_c * hx * sx) if (u > zero) & (u < wm1) else zero
        gv = dys * (inv_c * hy * sy) if (v > zero) & (v < hm1) else zero
        q0 = gu * iz
        q1 = gv * iz
        q2 = -(q0 * u + q1 * v)
        return valid, keep, e, q0, q1, q2, d

    @njit(inline="always")
    def _row_pose(P, j, yv):  # pragma: no cover - compiled
        """Row constants of warp ``j`` at row coordinate ``yv`` from ``P (J, 3, 4) = [M | a_3]``:
        ``(m_k0, m_k1 y + m_k2, a_k3)`` for ``k = 0, 1, 2``."""
        return (P[j, 0, 0], P[j, 0, 1] * yv + P[j, 0, 2], P[j, 0, 3],
                P[j, 1, 0], P[j, 1, 1] * yv + P[j, 1, 2], P[j, 1, 3],
                P[j, 2, 0], P[j, 2, 1] * yv + P[j, 2, 2], P[j, 2, 3])

    @njit(inline="always")
    def _row_consts(c):  # pragma: no cover - compiled
        return c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13]

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def _stats(src, tgt, xs, ys, src_idx, tgt_idx, P, c, acc):  # pragma: no cover - compiled
        """Pass 1 of the truncated L1: per row ``n_valid, n_kept, sum e, sum e^2`` into ``acc (J*H, 4)``.

        Arguments as :func:`_accumulate`.  (Storing per-pixel results for pass 2 stops the loop from
        vectorising, stores next to gathers from arrays that may alias: such a one-pass form was
        measured 4x slower than this pass, whose AVX-512 gathers make it about as fast as pass 2.)
        """
        J = P.shape[0]
        H = tgt.shape[2]
        W = tgt.shape[3]
        for row in prange(J * H):
            jr = wide_vectors(row)  # 16 float32 lanes (docvo.correction.fused.vector_width)
            j = jr // H
            y = jr - j * H
            r = _row_pose(P, j, ys[y])
            cc = _row_consts(c)
            zero = cc[12]
            one = cc[13]
            sf = src[src_idx[j]]
            tp = tgt[tgt_idx[j]]
            n_valid = n_keep = se = se2 = zero
            for x in range(W):
                valid, keep, e, _, _, _, _ = _pixel(x, xs[x], sf, W + 1, tp, y, r, cc)
                kf = one if keep else zero
                n_valid += one if valid else zero
                n_keep += kf
                se += kf * e
                se2 += kf * e * e
            acc[jr, 0], acc[jr, 1], acc[jr, 2], acc[jr, 3] = n_valid, n_keep, se, se2

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def _accumulate(src, tgt, expl, xs, ys, src_idx, tgt_idx, expl_idx, P, c, thr, acc):  # pragma: no cover - compiled
        """Per row ``n_valid``, ``sum w e`` and, for ``k = 0, 1, 2``, ``sum w g_k d x``,
        ``sum w g_k d``, ``sum w g_k`` into ``acc (J*H, 11)``, with ``w = keep * (e < thr[j]) *
        explain`` (``thr = inf``: untruncated L1); :func:`fused_warp_losses` turns these into
        ``dE/dA``.

        ``src (F, (H+1)*(W+1)*4)`` padded, interleaved image and depth; ``tgt (F, 4, H, W)`` target
        depth and image; ``expl (E, H, W)``; ``xs (W,)``, ``ys (H,)`` pixel coordinates; ``*_idx (J,)``
        planes of each warp; ``P (J, 3, 4) = [A_{:3} K^-1 | a_3]``, ``c`` (:func:`_constants`),
        ``thr (J,)`` and ``acc`` in the storage dtype.
        """
        J = P.shape[0]
        H = tgt.shape[2]
        W = tgt.shape[3]
        for row in prange(J * H):
            jr = wide_vectors(row)  # 16 float32 lanes (docvo.correction.fused.vector_width)
            j = jr // H
            y = jr - j * H
            r = _row_pose(P, j, ys[y])
            cc = _row_consts(c)
            zero = cc[12]
            one = cc[13]
            th = thr[j]
            sf = src[src_idx[j]]
            tp = tgt[tgt_idx[j]]
            er = expl[expl_idx[j], y]
            n_valid = zero
            loss = zero
            s0x = s0d = s0 = s1x = s1d = s1 = s2x = s2d = s2 = zero
            for x in range(W):
                xv = xs[x]
                valid, keep, e, q0, q1, q2, d = _pixel(x, xv, sf, W + 1, tp, y, r, cc)
                n_valid += one if valid else zero
                wgt = er[x] if keep & (e < th) else zero
                loss += wgt * e
                q0 *= wgt
                q1 *= wgt
                q2 *= wgt
                s0 += q0
                s1 += q1
                s2 += q2
                q0 *= d
                q1 *= d
                q2 *= d
                s0x += q0 * xv
                s0d += q0
                s1x += q1 * xv
                s1d += q1
                s2x += q2 * xv
                s2d += q2
            acc[jr, 0], acc[jr, 1] = n_valid, loss
            acc[jr, 2], acc[jr, 3], acc[jr, 4] = s0x, s0d, s0
            acc[jr, 5], acc[jr, 6], acc[jr, 7] = s1x, s1d, s1
            acc[jr, 8], acc[jr, 9], acc[jr, 10] = s2x, s2d, s2

    @njit(parallel=True, fastmath=_FASTMATH, error_model="numpy", cache=True)
    def _count_valid(depth, xs, ys, P, c, out):  # pragma: no cover - compiled
        """``out[j] =`` number of pixels of ``depth (J, H, W)`` that are valid under ``P[j]`` (as in
        :func:`_pixel`: depth > 0, z > eps, inside the image up to ``EDGE_TOL``)."""
        J, H, W = depth.shape
        for jj in prange(J):
            j = wide_vectors(jj)
            z_eps, edge_tol, wm1, hm1, zero, one = c[0], c[1], c[6], c[7], c[12], c[13]
            n = 0
            for y in range(H):
                r = _row_pose(P, j, ys[y])
                m0, r0, a03, m1, r1, a13, m2, r2, a23 = r
                for x in range(W):
                    d = depth[j, y, x]
                    xv = xs[x]
                    z = d * (m2 * xv + r2) + a23
                    zpos = z > z_eps
                    iz = one / (z if zpos else one)
                    u = (d * (m0 * xv + r0) + a03) * iz
                    v = (d * (m1 * xv + r1) + a13) * iz
                    ok = (d > zero) & zpos & (u >= -edge_tol) & (u <= wm1 + edge_tol) & (v >= -edge_tol) & (v <= hm1 + edge_tol)
                    n += 1 if ok else 0
            out[j] = n

    @njit(parallel=True, cache=True)
    def _pack(image, depth, src, tgt):  # pragma: no cover - compiled
        """Lay out ``n`` frames for the kernels in one pass (see :class:`FusedFrames`).

        ``image (n, C, H, W)``, ``depth (n, H, W)`` in the storage dtype; writes ``src (n, H+1, W+1, 4)``
        and ``tgt (n, 4, H, W)`` (every entry, padding included).
        """
        n, C, H, W = image.shape
        for fy in prange(n * (H + 1)):
            f = fy // (H + 1)
            y = fy - f * (H + 1)
            if y == H:  # the zero row of grid_sample's padding
                for x in range(W + 1):
                    for ch in range(4):
                        src[f, H, x, ch] = 0
                continue
            for x in range(W):
                d = depth[f, y, x]
                for ch in range(3):
                    v = image[f, ch, y, x] if ch < C else 0
                    src[f, y, x, ch] = v
                    tgt[f, 1 + ch, y, x] = v
                src[f, y, x, 3] = d
                tgt[f, 0, y, x] = d
            for ch in range(4):
                src[f, y, W, ch] = 0


def _shared(frame: Frame, K: Tensor) -> bool:
    """True when every batch element of ``frame`` holds the same data (broadcast batch-1 inputs)."""
    def bc(x: Tensor) -> bool:
        return x.shape[0] == 1 or x.stride(0) == 0

    tensors = [frame.image, frame.depth] + ([frame.explain] if frame.explain is not None else [])
    same_K = bc(K) or bool((K == K[:1]).all())
    return same_K and all(bc(x) for x in tensors)


class FusedFrames:
    """Frames of one problem batch laid out for the kernels (pose-free, built once per problem).

    Attributes:
        src: ``(F, (H+1) * (W+1) * 4)`` source planes: image (3 channels, zero-filled when ``C < 3``)
            and depth interleaved per pixel, one zero row and column appended (grid_sample's zero
            padding), so the four bilinear neighbours of a sample are two 32-byte runs.
        tgt: ``(F, 4, H, W)`` target planes: depth, image (3 channels).  The back-projected point
            ``d K^-1 [x, y, 1]`` is not stored: the kernels fold ``K^-1`` into the projection.
        kinv: ``(B, 3, 3)`` float64 ``K^-1`` of each batch element.
        xs, ys: ``(W,)``, ``(H,)`` pixel coordinates in the storage dtype.
        explain: ``(E, H, W)``; plane 0 is all ones (frames without a mask, or masks switched off).
        index, explain_index: ``[k][b]`` = plane of frame ``k``, batch element ``b``.
        channels: ``C``.
    """

    def __init__(self, frames: Sequence[Frame], K: Tensor) -> None:
        B, C, H, W = frames[0].image.shape
        if not 1 <= C <= 3:
            raise ValueError(f"the fused kernels handle 1 to 3 image channels, got {C}")
        counts = [1 if _shared(f, K) else B for f in frames]
        n_explain = 1 + sum(n for f, n in zip(frames, counts) if f.explain is not None)
        dt = np.float32 if frames[0].image.dtype == torch.float32 else np.float64
        src = np.empty((sum(counts), H + 1, W + 1, 4), dtype=dt)
        tgt = np.empty((sum(counts), 4, H, W), dtype=dt)
        explain = np.ones((n_explain, H, W), dtype=dt)
        self.kinv = np.linalg.inv(K.detach().to(torch.float64).numpy())
        self.xs, self.ys = np.arange(W, dtype=dt), np.arange(H, dtype=dt)
        self.index: list[list[int]] = []
        self.explain_index: list[list[int]] = []
        k = 0
        e = 1
        for f, n in zip(frames, counts):
            self.index.append([k + (0 if n == 1 else b) for b in range(B)])
            self.explain_index.append([0 if f.explain is None else e + (0 if n == 1 else b) for b in range(B)])
            # Any strides: _pack reads each pixel once, so a channels-last image (an HWC array
            # permuted to CHW) needs no contiguous copy first (about 0.7 ms per 832x256 image).
            image = f.image[:n].detach().numpy()
            depth = f.depth[:n, 0].detach().numpy()
            _pack(image, depth, src[k : k + n], tgt[k : k + n])
            if f.explain is not None:
                explain[e : e + n] = f.explain[:n, 0].detach().numpy()
                e += n
            k += n
        self.src = src.reshape(src.shape[0], -1)
        self.tgt, self.explain = tgt, explain
        self.channels, self.H, self.W = C, H, W


def _constants(frames: FusedFrames, terms: EnergyTerms) -> np.ndarray:
    """Kernel constants in the storage dtype: ``z_eps, edge_tol, d_max, 1 - tol, 1/C, occlusion code,
    W-1, H-1``, the normalisation factors ``2/(W-1), 2/(H-1)`` and ``(W-1)/2, (H-1)/2`` of
    sample_bilinear/grid_sample, and ``0, 1`` (the kernels' literals)."""
    W, H = frames.W, frames.H
    occ = _OCC_NONE if not terms.occlusion else (_OCC_PRINTED if terms.occlusion_form == "printed" else _OCC_COMPENSATED)
    return np.array(
        [Z_EPS, EDGE_TOL, terms.d_max, 1.0 - terms.occlusion_tol, 1.0 / frames.channels, occ,
         W - 1, H - 1, 2.0 / max(W - 1, 1), 2.0 / max(H - 1, 1), (W - 1) / 2, (H - 1) / 2, 0.0, 1.0],
        dtype=frames.tgt.dtype,
    )


def fused_warp_losses(
    A: np.ndarray, frames: FusedFrames, jobs: tuple[np.ndarray, np.ndarray, np.ndarray], terms: EnergyTerms
) -> tuple[np.ndarray, np.ndarray]:
    """Directional errors of ``J`` warps and their gradients w.r.t. ``A = K [R | t]``.

    Args:
        A: ``(J, 3, 4)`` projection matrices of the warps (source <- target); the kernels use them
            in the storage dtype of ``frames``.
        frames: the problem's :class:`FusedFrames`.
        jobs: ``(J,)`` int64 planes of each warp's source frame, target frame and target
            explainability mask (0 = none).
        terms: the energy's terms (loss ``"l1"`` or ``"l1_truncated"``).

    Returns:
        ``loss (J,)`` (``sum(w e) / count(valid)``, as :func:`docvo.correction.energy.warp_term`) and
        ``dloss/dA (J, 3, 4)``, both float64.
    """
    J = A.shape[0]
    H = frames.H
    src_idx, tgt_idx, expl_idx = jobs
    if not terms.explainability:
        expl_idx = np.zeros_like(expl_idx)
    c = _constants(frames, terms)
    dt = c.dtype
    # Warps are pair-major over the batch (FusedProblem._jobs): warp j belongs to element j % B.
    kinv = frames.kinv[np.arange(J) % frames.kinv.shape[0]]
    A64 = np.asarray(A, dtype=np.float64)
    P = np.concatenate([A64[:, :, :3] @ kinv, A64[:, :, 3:]], -1).astype(dt)
    thr = np.full(J, np.inf, dtype=dt)
    if terms.loss == "l1_truncated":
        # masked_mean_std over the kept pixels (population std); mean + std is the threshold.
        acc = np.empty((J * H, 4), dtype=dt)
        _stats(frames.src, frames.tgt, frames.xs, frames.ys, src_idx, tgt_idx, P, c, acc)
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
        thr = np.where(sums[:, 1] == 2, mean, thr).astype(dt)
    acc = np.empty((J * H, 11), dtype=dt)
    _accumulate(frames.src, frames.tgt, frames.explain, frames.xs, frames.ys, src_idx, tgt_idx, expl_idx, P, c, thr, acc)
    rows = acc.reshape(J, H, 11).astype(np.float64)
    n_valid = np.maximum(rows[:, :, 0].sum(1), 1.0)
    loss = rows[:, :, 1].sum(1) / n_valid
    # dE/dM_k = sum_p w g_k d [x, y, 1] (the y factor per row), dE/dA_{k,:3} = dE/dM_k K^-T.
    s = rows[:, :, 2:].reshape(J, H, 3, 3)  # (.., k, [sum g d x, sum g d, sum g])
    y = np.arange(H, dtype=np.float64)
    dM = np.stack([s[..., 0].sum(1), (s[..., 1] * y[None, :, None]).sum(1), s[..., 1].sum(1)], -1)  # (J, 3, 3)
    grad = np.concatenate([dM @ kinv.transpose(0, 2, 1), s[..., 2].sum(1)[..., None]], -1)
    # A pose with a non-finite entry has a non-finite energy (as in the reference, where NaN
    # coordinates reach grid_sample), not a silently empty one.
    loss[~np.isfinite(A64).reshape(J, -1).all(1)] = np.nan
    return loss, grad / n_valid[:, None, None]


class _FusedWarpLoss(torch.autograd.Function):
    """``A (J, 3, 4) -> loss (J,)`` with the kernels' exact ``dloss/dA`` as the backward."""

    @staticmethod
    def forward(ctx, A: Tensor, frames: FusedFrames, jobs: tuple[np.ndarray, ...], terms: EnergyTerms) -> Tensor:  # type: ignore[override]
        A64 = np.ascontiguousarray(A.detach().numpy(), dtype=np.float64)
        loss, grad = fused_warp_losses(A64, frames, jobs, terms)
        ctx.save_for_backward(torch.from_numpy(grad).to(A.dtype))
        return torch.from_numpy(loss).to(A.dtype)

    @staticmethod
    def backward(ctx, g: Tensor):  # type: ignore[override]
        (dA,) = ctx.saved_tensors
        return g[:, None, None] * dA, None, None, None


@dataclass
class FusedProblem:
    """A prepared DOC/DOC+ problem for the fused energy: frames (``B`` each) and intrinsics."""

    frames: FusedFrames
    K: Tensor  # (B, 3, 3)
    terms: EnergyTerms

    @staticmethod
    def build(frames: Sequence[Frame], K: Tensor, terms: EnergyTerms) -> "FusedProblem":
        return FusedProblem(FusedFrames(frames, K), K, terms)

    def _jobs(self, pairs: tuple[tuple[int, int], ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Planes of the warps ``frames[s] -> frames[t]`` for every batch element, pair-major."""
        fr = self.frames
        B = len(fr.index[0])
        src = np.array([fr.index[s][b] for s, _ in pairs for b in range(B)], dtype=np.int64)
        tgt = np.array([fr.index[t][b] for _, t in pairs for b in range(B)], dtype=np.int64)
        expl = np.array([fr.explain_index[t][b] for _, t in pairs for b in range(B)], dtype=np.int64)
        return src, tgt, expl

    def losses(self, T_src_tgt: Sequence[Tensor], pairs: Sequence[tuple[int, int]]) -> Tensor:
        """Directional errors ``(len(pairs), B)`` of warps ``frames[s] -> frames[t]`` with ``T_s_t (B, 4, 4)``."""
        T = torch.cat(list(T_src_tgt), 0)
        A = self.K.to(T.dtype).repeat(len(pairs), 1, 1) @ T[:, :3, :]
        return _FusedWarpLoss.apply(A, self.frames, self._jobs(tuple(pairs)), self.terms).reshape(len(pairs), -1)

    # The pose chain runs in float64 whatever the storage dtype (the kernels get ``A`` rounded to it),
    # exactly as in fused_pair_energy_grad / fused_triplet_energy_grad: the two fused routes then
    # agree to float64 round-off, and a pixel exactly at the truncation threshold falls the same way.

    def pair_energy(self, xi: Tensor) -> Tensor:
        """As :func:`docvo.correction.energy.pair_energy` for frames ``(prev, cur)``: ``xi (B, 6) -> (B,)``."""
        T = pose_exp(xi.to(torch.float64))
        e = self.losses([T, pose_inverse(T)], [(0, 1), (1, 0)])
        return (e[0] + e[1]).to(xi.dtype)

    def triplet_energy(self, xi_prev: Tensor, xi_cur: Tensor, alpha: float) -> Tensor:
        """As :func:`docvo.correction.energy.triplet_energy` for frames ``(f0, f1, f2)``: ``(B, 6) x2 -> (B,)``."""
        T_10 = pose_exp(xi_prev.to(torch.float64))
        T_21 = pose_exp(xi_cur.to(torch.float64))
        T_20 = T_10 @ T_21
        e = self.losses([T_21, pose_inverse(T_21), T_20, pose_inverse(T_20)], [(1, 2), (2, 1), (0, 2), (2, 0)])
        return (alpha * (e[0] + e[1]) + (1 - alpha) * (e[2] + e[3])).to(xi_cur.dtype)


def fused_pair_energy(xi: Tensor, prev: Frame, cur: Frame, K: Tensor, terms: EnergyTerms) -> Tensor:
    """Fused-kernel :func:`docvo.correction.energy.pair_energy` (same arguments, same value and gradient)."""
    return FusedProblem.build([prev, cur], K, terms).pair_energy(xi)


def fused_triplet_energy(
    xi_prev: Tensor, xi_cur: Tensor, f0: Frame, f1: Frame, f2: Frame, K: Tensor, terms: EnergyTerms, alpha: float
) -> Tensor:
    """Fused-kernel :func:`docvo.correction.energy.triplet_energy` (same arguments, same value and gradient)."""
    return FusedProblem.build([f0, f1, f2], K, terms).triplet_energy(xi_prev, xi_cur, alpha)


# ----------------------------------------------------------------------------- numpy Adam path
#
# The same energy and gradient without any torch graph: the pose chain (Rodrigues with its Taylor
# branch, inverse, DOC+ composition, K [R | t]) is differentiated by hand on the (B, 3, 3) blocks,
# and Adam is torch.optim.Adam's update (single-tensor CPU form) in numpy.  This removes the
# per-iteration cost of the autograd.Function, the tiny-tensor graph and the optimiser (about
# 1.5 ms per iteration at any image size).  Tests check it against the torch path.

_SKEW_BASIS = np.zeros((3, 3, 3))
_SKEW_BASIS[0, 2, 1], _SKEW_BASIS[0, 1, 2] = 1.0, -1.0
_SKEW_BASIS[1, 0, 2], _SKEW_BASIS[1, 2, 0] = 1.0, -1.0
_SKEW_BASIS[2, 1, 0], _SKEW_BASIS[2, 0, 1] = 1.0, -1.0


def _skew_np(r: np.ndarray) -> np.ndarray:
    """``[r]_x``: ``(B, 3) -> (B, 3, 3)``."""
    return np.einsum("kij,bk->bij", _SKEW_BASIS, r)


def so3_exp_and_jacobian(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rodrigues ``R(r)`` and ``dR/dr``: ``r (B, 3) float64 -> R (B, 3, 3), dR (B, 3, 3, 3)`` with
    ``dR[b, k] = dR / dr_k``; the same formula and Taylor branch as :func:`docvo.geometry.so3.so3_exp`.

    ``R = I + A [r]_x + B [r]_x^2`` with ``A(s), B(s)`` of ``s = theta^2``, so
    ``dR/dr_k = 2 r_k (A'(s) [r]_x + B'(s) [r]_x^2) + A E_k + B (E_k [r]_x + [r]_x E_k)``,
    ``E_k = [e_k]_x``.
    """
    s = (r * r).sum(-1)
    small = s < _SMALL_ANGLE**2
    s_safe = np.where(small, 1.0, s)
    th = np.sqrt(s_safe)
    sn, cs = np.sin(th), np.cos(th)
    A = np.where(small, 1 - s / 6 + s**2 / 120, sn / th)
    Bc = np.where(small, 0.5 - s / 24 + s**2 / 720, (1 - cs) / s_safe)
    dA = np.where(small, -1 / 6 + s / 60, (th * cs - sn) / (2 * th * s_safe))
    dB = np.where(small, -1 / 24 + s / 360, sn / (2 * th * s_safe) - (1 - cs) / s_safe**2)
    Kr = _skew_np(r)
    Kr2 = Kr @ Kr
    R = np.eye(3) + A[:, None, None] * Kr + Bc[:, None, None] * Kr2
    EK = np.einsum("kij,bjl->bkil", _SKEW_BASIS, Kr)  # E_k [r]_x
    KE = np.einsum("bij,kjl->bkil", Kr, _SKEW_BASIS)  # [r]_x E_k
    dR = (
        (2 * r)[:, :, None, None] * (dA[:, None, None, None] * Kr[:, None] + dB[:, None, None, None] * Kr2[:, None])
        + A[:, None, None, None] * _SKEW_BASIS[None]
        + Bc[:, None, None, None] * (EK + KE)
    )
    return R, dR


def _inverse_rt(R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``inv([R | t]) = [R^T | -R^T t]`` (as :func:`docvo.geometry.se3.pose_inverse`)."""
    Ri = R.transpose(0, 2, 1)
    return Ri, -(Ri @ t[..., None])[..., 0]


def _through_inverse(R: np.ndarray, t: np.ndarray, GRi: np.ndarray, Gti: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradient w.r.t. ``(R, t)`` of a function of ``inv([R | t])`` with gradient ``(GRi, Gti)``."""
    GR = GRi.transpose(0, 2, 1) - t[:, :, None] * Gti[:, None, :]
    Gt = -(R @ Gti[..., None])[..., 0]
    return GR, Gt


class _PoseBlocks:
    """``(R, t, dR/dr)`` of pose vectors ``xi (B, 6)`` float64."""

    def __init__(self, xi: np.ndarray) -> None:
        self.R, self.dR = so3_exp_and_jacobian(xi[:, :3])
        self.t = xi[:, 3:]

    def grad_xi(self, GR: np.ndarray, Gt: np.ndarray) -> np.ndarray:
        """``dE/dxi (B, 6)`` from ``dE/dR (B, 3, 3)`` and ``dE/dt (B, 3)``."""
        return np.concatenate([np.einsum("bij,bkij->bk", GR, self.dR), Gt], -1)


def _rt_matrix(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([R, t[:, :, None]], -1)


def _fused_problem_np(self: "FusedProblem") -> None:
    """Numpy copies of ``K`` (float64) and the warp jobs of DOC and DOC+ (cached on the problem)."""
    if getattr(self, "_K64", None) is None:
        self._K64 = self.K.detach().to(torch.float64).numpy()
        self._jobs_pair = self._jobs(((0, 1), (1, 0)))
        self._jobs_triplet = self._jobs(((1, 2), (2, 1), (0, 2), (2, 0))) if len(self.frames.index) >= 3 else None


def _warps_and_grads(self: "FusedProblem", Rs, ts, jobs) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """Losses ``(J, B)`` of warps with ``[R_j | t_j]`` and their gradients w.r.t. each ``(R_j, t_j)``."""
    K = self._K64
    M = np.concatenate([_rt_matrix(R, t) for R, t in zip(Rs, ts)], 0)
    A = np.tile(K, (len(Rs), 1, 1)) @ M
    loss, G = fused_warp_losses(A, self.frames, jobs, self.terms)
    GM = np.tile(K.transpose(0, 2, 1), (len(Rs), 1, 1)) @ G  # dE/d[R | t] = K^T dE/dA
    B = Rs[0].shape[0]
    grads = [(GM[j * B : (j + 1) * B, :, :3], GM[j * B : (j + 1) * B, :, 3]) for j in range(len(Rs))]
    return loss.reshape(len(Rs), B), grads


def fused_pair_energy_grad(problem: "FusedProblem", xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DOC energy ``(B,)`` and its gradient ``(B, 6)`` at pose vectors ``xi (B, 6)`` of
    ``T_prev_cur`` (float64), as :meth:`FusedProblem.pair_energy` and autograd give them."""
    _fused_problem_np(problem)
    P = _PoseBlocks(xi)
    Ri, ti = _inverse_rt(P.R, P.t)
    loss, ((GR0, Gt0), (GR1, Gt1)) = _warps_and_grads(problem, [P.R, Ri], [P.t, ti], problem._jobs_pair)
    GRb, Gtb = _through_inverse(P.R, P.t, GR1, Gt1)
    return loss[0] + loss[1], P.grad_xi(GR0 + GRb, Gt0 + Gtb)


def fused_triplet_energy_grad(
    problem: "FusedProblem", xi_prev: np.ndarray, xi_cur: np.ndarray, alpha: float
) -> tuple[np.ndarray, np.ndarray]:
    """DOC+ energy ``(B,)`` and its gradient ``(B, 12)`` w.r.t. ``(xi_prev, xi_cur)`` (float64), as
    :meth:`FusedProblem.triplet_energy` and autograd give them."""
    _fused_problem_np(problem)
    P10, P21 = _PoseBlocks(xi_prev), _PoseBlocks(xi_cur)
    R20 = P10.R @ P21.R
    t20 = (P10.R @ P21.t[..., None])[..., 0] + P10.t
    R12, t12 = _inverse_rt(P21.R, P21.t)
    R02, t02 = _inverse_rt(R20, t20)
    loss, g = _warps_and_grads(problem, [P21.R, R12, R20, R02], [P21.t, t12, t20, t02], problem._jobs_triplet)
    w = (alpha, alpha, 1 - alpha, 1 - alpha)
    (GR0, Gt0), (GR1, Gt1), (GR2, Gt2), (GR3, Gt3) = [(w[j] * a, w[j] * b) for j, (a, b) in enumerate(g)]
    a1, b1 = _through_inverse(P21.R, P21.t, GR1, Gt1)
    a3, b3 = _through_inverse(R20, t20, GR3, Gt3)
    GR20, Gt20 = GR2 + a3, Gt2 + b3
    # T_20 = T_10 @ T_21: R20 = R10 R21, t20 = R10 t21 + t10.
    GR10 = GR20 @ P21.R.transpose(0, 2, 1) + Gt20[:, :, None] * P21.t[:, None, :]
    GR21 = GR0 + a1 + P10.R.transpose(0, 2, 1) @ GR20
    Gt21 = Gt0 + b1 + (P10.R.transpose(0, 2, 1) @ Gt20[..., None])[..., 0]
    e = alpha * (loss[0] + loss[1]) + (1 - alpha) * (loss[2] + loss[3])
    return e, np.concatenate([P10.grad_xi(GR10, Gt20), P21.grad_xi(GR21, Gt21)], -1)


def fused_adam(
    energy_grad: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    init: Sequence[Tensor],
    lrs: Sequence[float],
    iterations: int,
    betas: tuple[float, float],
    eps: float,
) -> tuple[Tensor, Tensor, Tensor]:
    """Adam on parameter blocks ``init[k] (B, P_k)`` with rates ``lrs[k]``, every iterate recorded.

    The same iteration as :func:`docvo.correction.refine._adam_best_iterate` with ``torch.optim.Adam``
    (``m <- lerp(m, g, 1 - b1)``, ``v <- b2 v + (1 - b2) g^2``, ``x <- x - lr / (1 - b1^k) * m /
    (sqrt(v) / sqrt(1 - b2^k) + eps)``, in the parameters' dtype), including its rule for
    divergence: a problem whose energy, pose or gradient is not finite gets a zero gradient and is
    flagged.  ``energy_grad(x (B, P) float64) -> (energy (B,), gradient (B, P))``.

    Returns ``loss_history (N + 1, B)`` (inf where not finite), ``param_history (N + 1, B, P)`` and
    ``nonfinite (B,)``, as tensors in the parameters' dtype.
    """
    tdt = init[0].dtype
    dt = np.float32 if tdt == torch.float32 else np.float64
    x = np.concatenate([p.detach().numpy() for p in init], -1).astype(dt)
    lr = np.concatenate([np.full(p.shape[-1], float(r)) for p, r in zip(init, lrs)])
    B, P = x.shape
    b1, b2 = betas
    m = np.zeros_like(x)
    v = np.zeros_like(x)
    losses = np.empty((iterations + 1, B), dtype=dt)
    history = np.empty((iterations + 1, B, P), dtype=dt)
    nonfinite = np.zeros(B, dtype=bool)
    with np.errstate(all="ignore"):
        for it in range(iterations + 1):
            e, g = energy_grad(x.astype(np.float64))
            e = e.astype(dt)
            finite = np.isfinite(e) & np.isfinite(x).all(-1)
            nonfinite |= ~finite
            losses[it] = np.where(finite, e, np.inf)
            history[it] = x
            if it == iterations:
                break
            g = np.where(finite[:, None], g, 0.0).astype(dt)
            grad_ok = np.isfinite(g).all(-1)
            nonfinite |= ~grad_ok
            g[~grad_ok] = 0
            k = it + 1
            m += (g - m) * dt(1 - b1)
            v = v * dt(b2) + dt(1 - b2) * g * g
            step = (lr / (1 - b1**k)).astype(dt)
            denom = np.sqrt(v) / dt((1 - b2**k) ** 0.5) + dt(eps)
            x = x - step * m / denom
    return torch.from_numpy(losses), torch.from_numpy(history), torch.from_numpy(nonfinite)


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
    _count_valid(d, np.arange(0, W, stride, dtype=dt), np.arange(0, H, stride, dtype=dt), P, c, out)
    return torch.from_numpy(out)
