"""Rotations: ``[v]_x``, its inverse, and the SO(3) exponential and logarithm (axis-angle ``r``).

Every function is batched over any leading dimensions and works in float32 and float64.  The
exponential uses Taylor expansions near ``|r| = 0`` so that its derivative there is exact (the
skew-symmetric generator), and the logarithm switches to an eigenvector formula near ``|r| = pi``,
where the usual ``theta / (2 sin theta)`` formula loses all precision.
"""

from __future__ import annotations

import torch
from torch import Tensor

# Below this angle the Taylor series (to theta^4) are exact to float64 round-off.
_SMALL_ANGLE = 1e-3
# Above pi - this, so3_log uses the symmetric part of R (the skew part vanishes at pi).
_NEAR_PI = 1e-2


def skew(v: Tensor) -> Tensor:
    """``[v]_x``: ``(..., 3) -> (..., 3, 3)`` with ``skew(a) @ b == cross(a, b)``."""
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack([o, -z, y, z, o, -x, -y, x, o], dim=-1).reshape(*v.shape[:-1], 3, 3)


def vee(M: Tensor) -> Tensor:
    """Inverse of :func:`skew` on the skew part of ``M``: ``(..., 3, 3) -> (..., 3)``."""
    return torch.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], dim=-1
    ) * 0.5


def so3_exp(r: Tensor) -> Tensor:
    """Rodrigues' formula, ``r (..., 3) -> R (..., 3, 3)``.

    ``R = I + A [r]_x + B [r]_x^2`` with ``A = sin(theta)/theta``, ``B = (1 - cos theta)/theta^2``.
    Near ``theta = 0`` both use their Taylor series, so ``dR/dr`` at ``r = 0`` is the exact generator
    (Monodepth2's ``rot_from_axisangle`` normalises ``r`` and gets a zero gradient there).
    """
    theta2 = (r * r).sum(-1, keepdim=True)[..., None]  # (..., 1, 1)
    small = theta2 < _SMALL_ANGLE**2
    # The unused branch must stay finite, or its NaN gradient leaks through torch.where.
    theta2_safe = torch.where(small, torch.ones_like(theta2), theta2)
    theta_safe = theta2_safe.sqrt()
    A = torch.where(small, 1 - theta2 / 6 + theta2**2 / 120, torch.sin(theta_safe) / theta_safe)
    B = torch.where(small, 0.5 - theta2 / 24 + theta2**2 / 720, (1 - torch.cos(theta_safe)) / theta2_safe)
    K = skew(r)
    eye = torch.eye(3, dtype=r.dtype, device=r.device).expand_as(K)
    return eye + A * K + B * (K @ K)


def so3_log(R: Tensor) -> Tensor:
    """Axis-angle of a rotation matrix, ``R (..., 3, 3) -> r (..., 3)`` with ``|r| <= pi``.

    The angle comes from ``atan2(sin, cos)`` (precise at both ends, unlike ``acos``).  Near ``pi`` the
    axis is read from the symmetric part ``(R + R^T)/2 - cos(theta) I = (1 - cos theta) n n^T`` and its
    sign from the (small) skew part.  At exactly ``pi`` the sign of ``r`` is arbitrary.
    """
    w = vee(R)  # = sin(theta) n
    sin_t = w.norm(dim=-1)
    cos_t = ((R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]) - 1) * 0.5
    theta = torch.atan2(sin_t, cos_t)

    # Generic and small-angle branch: r = theta / sin(theta) * w.
    small = theta < _SMALL_ANGLE
    sin_safe = torch.where(small, torch.ones_like(sin_t), sin_t)
    scale = torch.where(small, 1 + theta**2 / 6 + 7 * theta**4 / 360, theta / sin_safe)
    r_generic = scale[..., None] * w

    # Near-pi branch: n from the largest column of the symmetric part.
    near_pi = theta > torch.pi - _NEAR_PI
    sym = 0.5 * (R + R.transpose(-1, -2))
    eye = torch.eye(3, dtype=R.dtype, device=R.device)
    one_minus_cos = torch.where(near_pi, 1 - cos_t, torch.ones_like(cos_t))
    nnT = (sym - cos_t[..., None, None] * eye) / one_minus_cos[..., None, None]
    diag = torch.diagonal(nnT, dim1=-2, dim2=-1)
    k = diag.argmax(dim=-1, keepdim=True)  # (..., 1)
    col = torch.gather(nnT, -1, k[..., None, :].expand(*nnT.shape[:-1], 1)).squeeze(-1)
    col_norm = col.norm(dim=-1, keepdim=True).clamp_min(torch.finfo(R.dtype).tiny)
    n = col / col_norm
    sign = torch.where((n * w).sum(-1, keepdim=True) < 0, -1.0, 1.0).to(R.dtype)
    r_pi = sign * n * theta[..., None]

    return torch.where(near_pi[..., None], r_pi, r_generic)
