"""Fused assembly of the IRLS normal equations of one warp (numba), for Gauss-Newton / LM.

:func:`docvo.gauss_newton.normal_equations_A` forms ``H = sum_p G_p (x) Xh_p Xh_p^T`` and
``g = sum_p b_p (x) Xh_p`` from the per-pixel factors of :class:`~docvo.gauss_newton.WarpLinearisation`
with about a dozen full-image PyTorch tensors (``omega``, ``S``, ``G``, the ``(B, N, 16)`` outer
products and one ``(B, 9, N) @ (B, N, 16)`` product); that assembly is about three quarters of a
linearisation's time.  Here one kernel pass per problem reads the factors and accumulates the 78
upper-triangle entries of ``H`` and the 12 of ``g`` per pixel in float64, so the result equals the
eager one to round-off (checked in float64 by ``tests/property/test_gauss_newton.py``).

What stays eager: the residuals, the bilinear-patch gradients and the masks
(:func:`~docvo.gauss_newton.linearise_warp`, which reuses :func:`docvo.energy.warp_term`), so the
energy, its masks and its truncation are defined in one place only.

Per pixel ``p`` (``C`` channels, ``omega_c = w_p / (C n max(|e_c|, eps))``):
``S = sum_c omega_c g_c g_c^T`` (2x2), ``s = sum_c omega_c e_c g_c``, ``G = duv_dq^T S duv_dq``
(3x3), ``b = duv_dq^T s``; ``H[(i,k),(j,l)] += G_ij Xh_k Xh_l`` and ``g[(i,k)] += b_i Xh_k`` with the
row-major index ``(i, k) = 4 i + k`` of ``A = T_src_tgt[:3, :]``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

try:  # numba is a runtime dependency; without it the eager assembly is used.
    from numba import njit, prange

    NUMBA_AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    NUMBA_AVAILABLE = False

#: Pixels per parallel chunk (partial sums are added in numpy afterwards).
CHUNK = 4096

if NUMBA_AVAILABLE:

    @njit(parallel=True, cache=True, error_model="numpy")
    def _assemble(e, grad, duv, Xh, w, n, eps, chunk, out):  # pragma: no cover - compiled
        """``out (B * n_chunks, 90)`` partial sums: 78 upper-triangle entries of ``H`` then ``g``.

        ``e (B, C, N)``, ``grad (B, C, N, 2)``, ``duv (B, N, 2, 3)``, ``Xh (B, N, 4)``, ``w (B, N)``,
        ``n (B,)`` arrays of one dtype (float32 or float64); sums in float64.
        """
        B, C, N = e.shape
        n_chunks = (N + chunk - 1) // chunk
        for job in prange(B * n_chunks):
            b = job // n_chunks
            start = (job - b * n_chunks) * chunk
            stop = min(start + chunk, N)
            acc = np.zeros(90)
            Gm = np.empty((3, 3))
            bv = np.empty(3)
            xh = np.empty(4)
            scale = 1.0 / (C * n[b])
            for p in range(start, stop):
                wp = w[b, p]
                if wp == 0.0:
                    continue
                suu = suv = svv = su = sv = 0.0
                for c in range(C):
                    ec = e[b, c, p]
                    om = wp * scale / max(abs(ec), eps)
                    gu = grad[b, c, p, 0]
                    gv = grad[b, c, p, 1]
                    suu += om * gu * gu
                    suv += om * gu * gv
                    svv += om * gv * gv
                    su += om * ec * gu
                    sv += om * ec * gv
                for i in range(3):
                    qui = duv[b, p, 0, i]
                    qvi = duv[b, p, 1, i]
                    bv[i] = su * qui + sv * qvi
                    for j in range(3):
                        quj = duv[b, p, 0, j]
                        qvj = duv[b, p, 1, j]
                        Gm[i, j] = qui * (suu * quj + suv * qvj) + qvi * (suv * quj + svv * qvj)
                for k in range(4):
                    xh[k] = Xh[b, p, k]
                m = 0
                for r in range(12):
                    i = r // 4
                    k = r - 4 * i
                    for s in range(r, 12):
                        j = s // 4
                        l = s - 4 * j
                        acc[m] += Gm[i, j] * xh[k] * xh[l]
                        m += 1
                for r in range(12):
                    i = r // 4
                    k = r - 4 * i
                    acc[78 + r] += bv[i] * xh[k]
            for m in range(90):
                out[job, m] = acc[m]


_TRIU = np.triu_indices(12)


def fused_unsupported_reason(*tensors: Tensor) -> str | None:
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


def assemble_normal_equations(
    e: Tensor, grad: Tensor, duv_dq: Tensor, Xh: Tensor, w: Tensor, n: Tensor, eps: float
) -> tuple[Tensor, Tensor]:
    """IRLS normal equations in ``A`` from one warp's linearisation factors.

    Args:
        e: ``(B, C, N)`` residuals; grad: ``(B, C, N, 2)`` image gradients at the samples;
        duv_dq: ``(B, N, 2, 3)``; Xh: ``(B, N, 4)`` homogeneous target points; w: ``(B, N)`` pixel
        weights; n: ``(B,)`` valid counts (the fields of
        :class:`~docvo.gauss_newton.WarpLinearisation`); eps: IRLS floor on ``|e|``.

    Returns:
        ``H (B, 12, 12)`` and ``g (B, 12)`` in ``e``'s dtype (accumulated in float64).
    """
    reason = fused_unsupported_reason(e, grad, duv_dq, Xh, w, n)
    if reason is not None:
        raise ValueError(f"fused normal equations cannot run: {reason}")
    if not eps > 0:
        raise ValueError(f"eps must be positive, got {eps}")
    B, C, N = e.shape
    n_chunks = max((N + CHUNK - 1) // CHUNK, 1)
    out = np.zeros((B * n_chunks, 90))
    dt = torch.float32 if e.dtype == torch.float32 else torch.float64
    _assemble(*(_np(t, dt) for t in (e, grad, duv_dq, Xh, w, n)), float(eps), CHUNK, out)
    sums = out.reshape(B, n_chunks, 90).sum(1)
    H = np.zeros((B, 12, 12))
    H[:, _TRIU[0], _TRIU[1]] = sums[:, :78]
    H = H + np.triu(H, 1).transpose(0, 2, 1)
    return torch.from_numpy(H).to(e.dtype), torch.from_numpy(sums[:, 78:].copy()).to(e.dtype)
