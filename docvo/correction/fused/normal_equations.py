"""Fused IRLS normal equations of one warp (numba), for Gauss-Newton / LM.

:func:`docvo.correction.gauss_newton.normal_equations_A` builds, eagerly, the per-pixel factors of
:class:`~docvo.correction.gauss_newton.WarpLinearisation` (projection derivative ``duv_dq``, bilinear-patch
image gradient from two extra ``grid_sample`` passes) and then
``H = sum_p G_p (x) Xh_p Xh_p^T``, ``g = sum_p b_p (x) Xh_p`` with about a dozen full-image tensors.
Here the energy's own :func:`docvo.correction.energy.warp_term` still gives the residuals, masks and
truncation (so they are defined in one place only), and one kernel pass per problem does the rest:
projection, ``duv_dq``, image gradient and the accumulation, in float64, of ``g`` and of the 60
sums from which ``H`` is unpacked (6 unique entries of the symmetric ``G`` times 10 of ``Xh Xh^T``).  It equals the eager result to round-off (float64 test in
``tests/property/test_gauss_newton.py``).

Per pixel ``p`` (``C`` channels, ``omega_c = w_p / (C n max(|e_c|, eps))``):
``S = sum_c omega_c g_c g_c^T`` (2x2), ``s = sum_c omega_c e_c g_c``, ``G = duv_dq^T S duv_dq``
(3x3), ``b = duv_dq^T s``; ``H[(i,k),(j,l)] += G_ij Xh_k Xh_l`` and ``g[(i,k)] += b_i Xh_k`` with the
row-major index ``(i, k) = 4 i + k`` of ``A = T_src_tgt[:3, :]``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from docvo.correction.config import EnergyTerms
from docvo.correction.energy import Frame, warp_term
from docvo.geometry.warp import Z_EPS

try:  # numba is a runtime dependency; without it the eager assembly is used.
    from numba import njit, prange

    NUMBA_AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    NUMBA_AVAILABLE = False

#: Pixels per parallel chunk (partial sums are added in numpy afterwards).
CHUNK = 4096

if NUMBA_AVAILABLE:

    @njit(parallel=True, cache=True, error_model="numpy")
    def _linearise_assemble(img, img_idx, X, x_idx, A, Kd, e, w, n, eps, z_eps, chunk, out):  # pragma: no cover - compiled
        """``out (B * n_chunks, 72)`` partial sums (60 products of ``G`` and ``Xh Xh^T`` entries, see
        :func:`_finish`, then the 12 of ``g``) from
        the projection, its derivative ``duv_dq``, the bilinear-patch image gradient
        (:func:`docvo.correction.gauss_newton.bilinear_gradient`) and the residuals, per pixel.

        ``img (F, C, H, W)`` source images (plane ``img_idx[b]`` for problem ``b``), ``X (G, 3, N)``
        target points (plane ``x_idx[b]``), ``A (B, 3, 4)`` = ``T_src_tgt[:3]``, ``Kd (B, 3, 3)``, ``e (B, C, N)``,
        ``w (B, N)``, ``n (B,)``; sums in float64.
        """
        B, C, N = e.shape
        H = img.shape[2]
        W = img.shape[3]
        n_chunks = (N + chunk - 1) // chunk
        for job in prange(B * n_chunks):
            b = job // n_chunks
            start = (job - b * n_chunks) * chunk
            stop = min(start + chunk, N)
            acc = np.zeros(72)
            scale = 1.0 / (C * n[b])
            f = img_idx[b]
            g = x_idx[b]
            # The pose and K are loop invariants: scalars, so they stay in registers.
            a00, a01, a02, a03 = A[b, 0, 0], A[b, 0, 1], A[b, 0, 2], A[b, 0, 3]
            a10, a11, a12, a13 = A[b, 1, 0], A[b, 1, 1], A[b, 1, 2], A[b, 1, 3]
            a20, a21, a22, a23 = A[b, 2, 0], A[b, 2, 1], A[b, 2, 2], A[b, 2, 3]
            k00, k01, k02 = Kd[b, 0, 0], Kd[b, 0, 1], Kd[b, 0, 2]
            k10, k11, k12 = Kd[b, 1, 0], Kd[b, 1, 1], Kd[b, 1, 2]
            k20, k21, k22 = Kd[b, 2, 0], Kd[b, 2, 1], Kd[b, 2, 2]
            for p in range(start, stop):
                wp = w[b, p]
                if wp == 0.0:
                    continue
                x0 = X[g, 0, p] * 1.0
                x1 = X[g, 1, p] * 1.0
                x2 = X[g, 2, p] * 1.0
                q0 = a00 * x0 + a01 * x1 + a02 * x2 + a03
                q1 = a10 * x0 + a11 * x1 + a12 * x2 + a13
                q2 = a20 * x0 + a21 * x1 + a22 * x2 + a23
                z = max(k20 * q0 + k21 * q1 + k22 * q2, z_eps)
                # True divisions for the sample position (its floor picks the bilinear patch).
                u = (k00 * q0 + k01 * q1 + k02 * q2) / z
                v = (k10 * q0 + k11 * q1 + k12 * q2) / z
                iz = 1.0 / z
                qu0 = (k00 - u * k20) * iz
                qu1 = (k01 - u * k21) * iz
                qu2 = (k02 - u * k22) * iz
                qv0 = (k10 - v * k20) * iz
                qv1 = (k11 - v * k21) * iz
                qv2 = (k12 - v * k22) * iz
                uc = min(max(u, 0.0), W - 1.0)
                vc = min(max(v, 0.0), H - 1.0)
                fu = np.floor(uc)
                fv = np.floor(vc)
                ax = uc - fu
                ay = vc - fv
                fui = int(fu)
                fvi = int(fv)
                u0 = min(fui, W - 2)
                v0 = min(fvi, H - 2)
                u_in = (u >= 0.0) and (u <= W - 1.0)
                v_in = (v >= 0.0) and (v <= H - 1.0)
                suu = suv = svv = su = sv = 0.0
                for c in range(C):
                    gu = 0.0
                    gv = 0.0
                    if u_in:
                        gu = (1.0 - ay) * (img[f, c, fvi, u0 + 1] - img[f, c, fvi, u0])
                        if fvi + 1 < H:
                            gu += ay * (img[f, c, fvi + 1, u0 + 1] - img[f, c, fvi + 1, u0])
                    if v_in:
                        gv = (1.0 - ax) * (img[f, c, v0 + 1, fui] - img[f, c, v0, fui])
                        if fui + 1 < W:
                            gv += ax * (img[f, c, v0 + 1, fui + 1] - img[f, c, v0, fui + 1])
                    ec = e[b, c, p] * 1.0
                    om = wp * scale / max(abs(ec), eps)
                    suu += om * gu * gu
                    suv += om * gu * gv
                    svv += om * gv * gv
                    su += om * ec * gu
                    sv += om * ec * gv
                # m_u = S q_u-part, m_v: rows of S duv_dq; G = q_u m_u^T + q_v m_v^T (symmetric).
                mu0 = suu * qu0 + suv * qv0
                mu1 = suu * qu1 + suv * qv1
                mu2 = suu * qu2 + suv * qv2
                mv0 = suv * qu0 + svv * qv0
                mv1 = suv * qu1 + svv * qv1
                mv2 = suv * qu2 + svv * qv2
                gt = (
                    qu0 * mu0 + qv0 * mv0, qu0 * mu1 + qv0 * mv1, qu0 * mu2 + qv0 * mv2,
                    qu1 * mu1 + qv1 * mv1, qu1 * mu2 + qv1 * mv2, qu2 * mu2 + qv2 * mv2,
                )
                ot = (x0 * x0, x0 * x1, x0 * x2, x0, x1 * x1, x1 * x2, x1, x2 * x2, x2, 1.0)
                for a in range(6):
                    ga = gt[a]
                    for c in range(10):
                        acc[a * 10 + c] += ga * ot[c]
                b0 = su * qu0 + sv * qv0
                b1 = su * qu1 + sv * qv1
                b2 = su * qu2 + sv * qv2
                bt = (b0, b1, b2)
                xt = (x0, x1, x2, 1.0)
                for i in range(3):
                    for k in range(4):
                        acc[60 + 4 * i + k] += bt[i] * xt[k]
            for m in range(72):
                out[job, m] = acc[m]


#: Unique entries of the symmetric 3x3 ``G`` and 4x4 ``Xh Xh^T``, in the order of the kernel's
#: ``gt`` and ``ot`` tuples, and where ``H[(i,k), (j,l)]`` lies among its 60 sums
#: ``sum_p G_a O_c`` (index ``a * 10 + c``).
_G6 = np.array([(i, j) for i in range(3) for j in range(i, 3)], dtype=np.int64)
_O10 = np.array([(k, l) for k in range(4) for l in range(k, 4)], dtype=np.int64)
_H_INDEX = np.array(
    [
        [
            [tuple(r) for r in _G6].index((min(i, j), max(i, j))) * 10 + [tuple(r) for r in _O10].index((min(k, l), max(k, l)))
            for j in range(3) for l in range(4)
        ]
        for i in range(3) for k in range(4)
    ],
    dtype=np.int64,
)


def fused_normal_equations_unsupported_reason(*tensors: Tensor) -> str | None:
    """Why the fused assembly cannot run on these tensors, or None when it can."""
    if not NUMBA_AVAILABLE:
        return "numba is not installed"
    for t in tensors:
        if t.device.type != "cpu":
            return f"tensors are on {t.device} (the kernel runs on the CPU)"
    return None


def _np(t: Tensor, dtype: torch.dtype) -> np.ndarray:
    """A C-contiguous numpy view (a copy only where the tensor is strided or of another dtype): the
    kernel reads float32 or float64 and accumulates in float64 either way, so float32 factors are
    not widened up front (that copy cost more than the kernel)."""
    return np.ascontiguousarray(t.detach().to(dtype).numpy())


def _shared_planes(image: Tensor) -> tuple[Tensor, np.ndarray]:
    """The distinct planes of a batch and each problem's plane: a broadcast batch (stride 0 or
    batch 1) is passed once, not copied per problem."""
    B = image.shape[0]
    if B == 1 or image.stride(0) == 0:
        return image[:1], np.zeros(B, dtype=np.int64)
    return image, np.arange(B, dtype=np.int64)


def _finish(out: np.ndarray, B: int, n_chunks: int, dtype: torch.dtype) -> tuple[Tensor, Tensor]:
    """Add the chunks' partial sums and unpack ``H (B, 12, 12)`` (exactly symmetric) and ``g``."""
    sums = out.reshape(B, n_chunks, 72).sum(1)
    H = sums[:, _H_INDEX]
    return torch.from_numpy(H).to(dtype), torch.from_numpy(sums[:, 60:].copy()).to(dtype)


def fused_normal_equations_A(src: Frame, tgt: Frame, T_src_tgt: Tensor, K: Tensor, terms: EnergyTerms, eps: float) -> tuple[Tensor, Tensor]:
    """:func:`docvo.correction.gauss_newton.normal_equations_A` with everything after the energy's own
    :func:`~docvo.correction.energy.warp_term` (residuals, masks, truncation) in one kernel pass: projection,
    ``duv_dq``, bilinear-patch image gradient and the assembly.  Images need ``H, W >= 2``.

    Returns ``H (B, 12, 12)``, ``g (B, 12)`` in the frames' dtype.
    """
    term = warp_term(src, tgt, T_src_tgt, K, terms)
    B, C, Hh, Ww = term.warped.shape
    if Hh < 2 or Ww < 2:
        raise ValueError(f"fused normal equations need images of at least 2 x 2 pixels, got {Hh} x {Ww}")
    dt = torch.float32 if term.warped.dtype == torch.float32 else torch.float64
    planes, idx = _shared_planes(src.image)
    points, x_idx = _shared_planes(tgt.points.points)
    e = (term.warped - tgt.image).reshape(B, C, -1)
    w = term.weight.reshape(B, -1)
    n = term.valid.flatten(1).sum(1).clamp_min(1).to(dt)
    N = e.shape[-1]
    n_chunks = max((N + CHUNK - 1) // CHUNK, 1)
    out = np.zeros((B * n_chunks, 72))
    _linearise_assemble(
        _np(planes, dt), idx, _np(points, dt), x_idx, _np(T_src_tgt[:, :3, :], torch.float64), _np(K, torch.float64),
        _np(e, dt), _np(w, dt), _np(n, dt), float(eps), float(Z_EPS), CHUNK, out,
    )
    return _finish(out, B, n_chunks, e.dtype)
