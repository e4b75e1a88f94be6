"""Rigid-body transforms on the paper's pose vector ``xi = (r, t)``.

Conventions (``docs/CONVENTIONS.md``):

* ``T_a_b`` is a ``...x4x4`` homogeneous transform mapping points of frame ``b`` into frame ``a``:
  ``p_a = T_a_b @ p_b``.
* The pose vector is the paper's 6-vector ``xi = (r, t)``: axis-angle ``r`` (Rodrigues) and the
  translation ``t`` itself, ``T = [R(r) t; 0 1]``.  This is *not* the SE(3) exponential (no ``V(r)``
  coupling of ``t``): the paper optimises ``r`` and ``t`` directly.

Every torch function is batched over any leading dimensions and works in float32 and float64.
The numpy twins (suffix ``_np``) act on the blocks ``(R (B, 3, 3), t (B, 3))`` of ``[R | t]`` and come
with their vector-Jacobian products (``_vjp``: the gradient with respect to the inputs of a function
whose gradient with respect to the output is given), for code that differentiates the pose chain by
hand (the fused correction path).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from docvo.geometry.so3 import so3_exp, so3_log, vee


def pose_exp(xi: Tensor) -> Tensor:
    """The paper's pose vector to a transform: ``xi (..., 6) = (r, t) -> T (..., 4, 4)``."""
    if xi.shape[-1] != 6:
        raise ValueError(f"pose_exp: xi must have shape (..., 6), got {tuple(xi.shape)}")
    R = so3_exp(xi[..., :3])
    t = xi[..., 3:, None]
    top = torch.cat([R, t], dim=-1)
    bottom = torch.zeros(*xi.shape[:-1], 1, 4, dtype=xi.dtype, device=xi.device)
    bottom[..., 0, 3] = 1
    return torch.cat([top, bottom], dim=-2)


def pose_log(T: Tensor) -> Tensor:
    """Inverse of :func:`pose_exp`: ``T (..., 4, 4) -> xi (..., 6)``, rotation part with ``|r| <= pi``."""
    return torch.cat([so3_log(T[..., :3, :3]), T[..., :3, 3]], dim=-1)


def pose_inverse(T: Tensor) -> Tensor:
    """``T_b_a`` from ``T_a_b`` using ``R^T`` (exact for rigid transforms, no general matrix inverse)."""
    R_inv = T[..., :3, :3].transpose(-1, -2)
    t_inv = -R_inv @ T[..., :3, 3:]
    out = torch.zeros_like(T)
    out[..., :3, :3] = R_inv
    out[..., :3, 3:] = t_inv
    out[..., 3, 3] = 1
    return out


def pose_compose(T_a_b: Tensor, T_b_c: Tensor) -> Tensor:
    """``T_a_c = T_a_b @ T_b_c`` (broadcast over leading dimensions)."""
    return T_a_b @ T_b_c


def pose_inverse_np(R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numpy twin of :func:`pose_inverse` on blocks: ``[R | t] -> [R^T | -R^T t]``, ``(B, 3, 3), (B, 3)``."""
    Ri = R.transpose(0, 2, 1)
    return Ri, -(Ri @ t[..., None])[..., 0]


def pose_inverse_np_vjp(R: np.ndarray, t: np.ndarray, G_Ri: np.ndarray, G_ti: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradient w.r.t. ``(R, t)`` of a function of :func:`pose_inverse_np` ``(R, t)`` whose gradient
    w.r.t. the inverse is ``(G_Ri (B, 3, 3), G_ti (B, 3))``."""
    G_R = G_Ri.transpose(0, 2, 1) - t[:, :, None] * G_ti[:, None, :]
    G_t = -(R @ G_ti[..., None])[..., 0]
    return G_R, G_t


def pose_compose_np(R_ab: np.ndarray, t_ab: np.ndarray, R_bc: np.ndarray, t_bc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numpy twin of :func:`pose_compose` on blocks: ``T_a_c = T_a_b T_b_c``, i.e.
    ``R_ac = R_ab R_bc``, ``t_ac = R_ab t_bc + t_ab``."""
    return R_ab @ R_bc, (R_ab @ t_bc[..., None])[..., 0] + t_ab


def pose_compose_np_vjp(
    R_ab: np.ndarray, t_ab: np.ndarray, R_bc: np.ndarray, t_bc: np.ndarray, G_R: np.ndarray, G_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gradients w.r.t. ``(R_ab, t_ab, R_bc, t_bc)`` of a function of :func:`pose_compose_np` whose
    gradient w.r.t. ``(R_ac, t_ac)`` is ``(G_R (B, 3, 3), G_t (B, 3))``."""
    R_ab_T = R_ab.transpose(0, 2, 1)
    G_R_ab = G_R @ R_bc.transpose(0, 2, 1) + G_t[:, :, None] * t_bc[:, None, :]
    return G_R_ab, G_t, R_ab_T @ G_R, (R_ab_T @ G_t[..., None])[..., 0]


def rotation_angle(T_or_R: Tensor) -> Tensor:
    """Rotation angle in radians of ``(..., 4, 4)`` transforms or ``(..., 3, 3)`` rotations."""
    R = T_or_R[..., :3, :3]
    sin_t = vee(R).norm(dim=-1)
    cos_t = ((R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]) - 1) * 0.5
    return torch.atan2(sin_t, cos_t)


def relative_pose_error(T_est: Tensor, T_ref: Tensor) -> tuple[Tensor, Tensor]:
    """Rotation error (rad) and translation error (m) of ``E = inv(T_ref) @ T_est``."""
    E = pose_inverse(T_ref) @ T_est
    return rotation_angle(E), E[..., :3, 3].norm(dim=-1)
