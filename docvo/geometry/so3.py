"""Rotations: ``[v]_x``, its inverse, and the SO(3) exponential and logarithm (axis-angle ``r``).

Every torch function is batched over any leading dimensions and works in float32 and float64.  The
exponential uses Taylor expansions near ``|r| = 0`` so that its derivative there is exact (the
skew-symmetric generator), and the logarithm switches to an eigenvector formula near ``|r| = pi``,
where the usual ``theta / (2 sin theta)`` formula loses all precision.

Numpy twins (suffix ``_np``, ``(B, ...)`` float64 arrays) serve code that differentiates by hand
without a torch graph (the fused correction path): :func:`skew_np`, :func:`so3_exp_np`,
:func:`so3_left_jacobian_np` and :func:`so3_exp_and_jacobian_np`.  All of them take their
Rodrigues coefficients, Taylor branch included, from one function, :func:`_rodrigues_coefficients`.  Conventions: ``docs/CONVENTIONS.md``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from torch import Tensor

# Below this angle the Taylor series (to theta^4) are exact to float64 round-off.
_SMALL_ANGLE = 1e-3
# Above pi - this, so3_log uses the symmetric part of R (the skew part vanishes at pi).
_NEAR_PI = 1e-2


def skew(v: Tensor) -> Tensor:
    """``[v]_x``: ``(..., 3) -> (..., 3, 3)`` with ``skew(a) @ b == cross(a, b)``.

    Examples:
        >>> a, b = torch.tensor([1.0, 2.0, 3.0]), torch.tensor([-1.0, 0.5, 2.0])
        >>> torch.allclose(skew(a) @ b, torch.linalg.cross(a, b))
        True
    """
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack([o, -z, y, z, o, -x, -y, x, o], dim=-1).reshape(*v.shape[:-1], 3, 3)


def vee(M: Tensor) -> Tensor:
    """Inverse of :func:`skew` on the skew part of ``M``: ``(..., 3, 3) -> (..., 3)``.

    Examples:
        >>> v = torch.tensor([0.1, -0.2, 0.3])
        >>> torch.allclose(vee(skew(v)), v)
        True
    """
    return torch.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], dim=-1
    ) * 0.5


class _Rodrigues(NamedTuple):
    """Rodrigues coefficients at ``s = theta^2`` (arrays or tensors of one shape)."""

    small: Any  # s below the Taylor threshold
    s_safe: Any  # s, or 1 on the Taylor branch (keeps the unused branch, and its gradient, finite)
    theta: Any  # sqrt(s_safe)
    sin: Any  # sin(theta)
    cos: Any  # cos(theta)
    A: Any  # sin(theta) / theta
    B: Any  # (1 - cos theta) / theta^2


def _rodrigues_coefficients(s: Any, xp: Any) -> _Rodrigues:
    """``A(s) = sin(theta)/theta`` and ``B(s) = (1 - cos theta)/theta^2`` at ``s = theta^2`` for
    ``xp = torch`` (tensors) or ``xp = numpy`` (arrays), with their Taylor series (to ``s^2``) below
    ``_SMALL_ANGLE``: the one definition behind :func:`so3_exp` and :func:`so3_exp_and_jacobian_np`."""
    small = s < _SMALL_ANGLE**2
    # The unused branch must stay finite, or its NaN gradient leaks through torch.where.
    s_safe = xp.where(small, 1.0, s)
    theta = xp.sqrt(s_safe)
    sin, cos = xp.sin(theta), xp.cos(theta)
    A = xp.where(small, 1 - s / 6 + s**2 / 120, sin / theta)
    B = xp.where(small, 0.5 - s / 24 + s**2 / 720, (1 - cos) / s_safe)
    return _Rodrigues(small, s_safe, theta, sin, cos, A, B)


def so3_exp(r: Tensor) -> Tensor:
    """Rodrigues' formula, ``r (..., 3) -> R (..., 3, 3)``.

    ``R = I + A [r]_x + B [r]_x^2`` with ``A = sin(theta)/theta``, ``B = (1 - cos theta)/theta^2``.
    Near ``theta = 0`` both use their Taylor series, so ``dR/dr`` at ``r = 0`` is the exact generator
    (Monodepth2's ``rot_from_axisangle`` normalises ``r`` and gets a zero gradient there).

    Examples:
        A quarter turn about z takes the x axis to the y axis; any leading dimensions are a batch:

        >>> R = so3_exp(torch.tensor([0.0, 0.0, torch.pi / 2]))
        >>> torch.allclose(R @ torch.tensor([1.0, 0.0, 0.0]), torch.tensor([0.0, 1.0, 0.0]), atol=1e-6)
        True
        >>> so3_exp(torch.zeros(2, 5, 3)).shape
        torch.Size([2, 5, 3, 3])
    """
    theta2 = (r * r).sum(-1, keepdim=True)[..., None]  # (..., 1, 1)
    c = _rodrigues_coefficients(theta2, torch)
    K = skew(r)
    eye = torch.eye(3, dtype=r.dtype, device=r.device).expand_as(K)
    return eye + c.A * K + c.B * (K @ K)


#: ``E_k = [e_k]_x`` for the unit vectors ``e_k``: ``(3, 3, 3)``, ``[r]_x = sum_k r_k E_k``.
_SKEW_BASIS = np.zeros((3, 3, 3))
_SKEW_BASIS[0, 2, 1], _SKEW_BASIS[0, 1, 2] = 1.0, -1.0
_SKEW_BASIS[1, 0, 2], _SKEW_BASIS[1, 2, 0] = 1.0, -1.0
_SKEW_BASIS[2, 1, 0], _SKEW_BASIS[2, 0, 1] = 1.0, -1.0


def skew_np(r: np.ndarray) -> np.ndarray:
    """Numpy twin of :func:`skew`: ``r (B, 3) -> [r]_x (B, 3, 3)``.

    Examples:
        >>> r = np.array([[0.1, -0.2, 0.3]])
        >>> np.array_equal(skew_np(r), skew(torch.from_numpy(r)).numpy())
        True
    """
    return np.einsum("kij,bk->bij", _SKEW_BASIS, r)


def so3_exp_np(r: np.ndarray) -> np.ndarray:
    """Numpy twin of :func:`so3_exp`: ``r (B, 3) float64 -> R (B, 3, 3)`` (same coefficients and
    Taylor branch).

    Examples:
        >>> r = np.array([[0.1, -0.2, 0.3], [0.0, 0.0, 0.0]])
        >>> np.allclose(so3_exp_np(r), so3_exp(torch.from_numpy(r)).numpy(), rtol=0, atol=1e-15)
        True
    """
    c = _rodrigues_coefficients((r * r).sum(-1), np)
    Kr = skew_np(r)
    return np.eye(3) + c.A[:, None, None] * Kr + c.B[:, None, None] * (Kr @ Kr)


# Below this angle the left Jacobian's C(s) = (theta - sin theta) / theta^3 uses its Taylor series
# (to s^3, exact to float64 round-off here); above it the cancellation in theta - sin theta costs
# at most ~1e-11 of C's relative precision.
_SMALL_ANGLE_C = 1e-2


def so3_left_jacobian_np(r: np.ndarray) -> np.ndarray:
    """The left Jacobian of SO(3), ``r (B, 3) float64 -> J_l (B, 3, 3)``: column ``k`` is
    ``vee(dR/dr_k R^T)``, the left increment that ``r_k`` moves ``R = so3_exp(r)`` by
    (``exp(r + dr) = exp([J_l dr]_x) exp(r)`` to first order).

    ``J_l = I + B [r]_x + C [r]_x^2`` with ``B = (1 - cos theta)/theta^2`` (the Rodrigues
    coefficient of :func:`so3_exp`) and ``C = (theta - sin theta)/theta^3``; regular at ``theta = 0``
    (``J_l = I``) and at ``pi``.

    Examples:
        The identity at ``r = 0``; elsewhere the first-order left increment of a small step ``dr``:

        >>> np.array_equal(so3_left_jacobian_np(np.zeros((1, 3))), np.eye(3)[None])
        True
        >>> r, dr = np.array([[0.3, -0.2, 0.5]]), np.array([[1e-6, 2e-6, -1e-6]])
        >>> step = so3_exp_np(r + dr) @ so3_exp_np(r).transpose(0, 2, 1)  # exp([J_l dr]_x)
        >>> np.allclose(step, so3_exp_np((so3_left_jacobian_np(r) @ dr[..., None])[..., 0]), rtol=0, atol=1e-11)
        True
    """
    s = (r * r).sum(-1)
    c = _rodrigues_coefficients(s, np)
    small = s < _SMALL_ANGLE_C**2
    s_safe = np.where(small, 1.0, s)
    C = np.where(small, 1 / 6 - s / 120 + s**2 / 5040 - s**3 / 362880, (1 - c.A) / s_safe)
    Kr = skew_np(r)
    return np.eye(3) + c.B[:, None, None] * Kr + C[:, None, None] * (Kr @ Kr)


def so3_exp_and_jacobian_np(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numpy twin of :func:`so3_exp` with its derivative: ``r (B, 3) float64 -> R (B, 3, 3),
    dR (B, 3, 3, 3)`` with ``dR[b, k] = dR / dr_k`` (same coefficients and Taylor branch).

    ``dR/dr_k = [J_l e_k]_x R`` with the left Jacobian ``J_l`` (:func:`so3_left_jacobian_np`):
    a dozen array operations at any batch size, where differentiating Rodrigues' formula term by
    term took three times as long at batch 1.

    Examples:
        ``dR`` against central differences of :func:`so3_exp_np`:

        >>> r, h = np.array([[0.3, -0.2, 0.5]]), 1e-6
        >>> R, dR = so3_exp_and_jacobian_np(r)
        >>> fd = [(so3_exp_np(r + h * e) - so3_exp_np(r - h * e)) / (2 * h) for e in np.eye(3)]
        >>> np.allclose(R, so3_exp_np(r)), np.allclose(dR[0], np.stack(fd)[:, 0], atol=1e-8)
        (True, True)
    """
    R = so3_exp_np(r)
    Jl = so3_left_jacobian_np(r)
    B = r.shape[0]
    dR = skew_np(Jl.transpose(0, 2, 1).reshape(B * 3, 3)).reshape(B, 3, 3, 3) @ R[:, None]
    return R, dR


def so3_log(R: Tensor) -> Tensor:
    """Axis-angle of a rotation matrix, ``R (..., 3, 3) -> r (..., 3)`` with ``|r| <= pi``.

    The angle comes from ``atan2(sin, cos)`` (precise at both ends, unlike ``acos``).  Near ``pi`` the
    axis is read from the symmetric part ``(R + R^T)/2 - cos(theta) I = (1 - cos theta) n n^T`` and its
    sign from the (small) skew part.  At exactly ``pi`` the sign of ``r`` is arbitrary.

    Examples:
        >>> r = torch.tensor([0.3, -0.1, 0.2], dtype=torch.float64)
        >>> torch.allclose(so3_log(so3_exp(r)), r)
        True
        >>> near_pi = torch.tensor([0.0, 3.14159, 0.0], dtype=torch.float64)  # where theta / sin(theta) fails
        >>> torch.allclose(so3_log(so3_exp(near_pi)), near_pi)
        True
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
