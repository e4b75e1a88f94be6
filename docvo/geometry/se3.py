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
    """The paper's pose vector to a transform: ``xi (..., 6) = (r, t) -> T (..., 4, 4)``.

    Examples:
        ``r = 0`` gives a pure translation by ``t``:

        >>> T = pose_exp(torch.tensor([0.0, 0.0, 0.0, 1.0, 2.0, 3.0]))
        >>> T[:3, 3].tolist(), torch.equal(T[:3, :3], torch.eye(3)), T[3].tolist()
        ([1.0, 2.0, 3.0], True, [0.0, 0.0, 0.0, 1.0])
    """
    if xi.shape[-1] != 6:
        raise ValueError(f"pose_exp: xi must have shape (..., 6), got {tuple(xi.shape)}")
    R = so3_exp(xi[..., :3])
    t = xi[..., 3:, None]
    top = torch.cat([R, t], dim=-1)
    bottom = torch.zeros(*xi.shape[:-1], 1, 4, dtype=xi.dtype, device=xi.device)
    bottom[..., 0, 3] = 1
    return torch.cat([top, bottom], dim=-2)


def pose_log(T: Tensor) -> Tensor:
    """Inverse of :func:`pose_exp`: ``T (..., 4, 4) -> xi (..., 6)``, rotation part with ``|r| <= pi``.

    Examples:
        >>> xi = torch.tensor([0.1, -0.2, 0.3, 1.0, 2.0, 3.0], dtype=torch.float64)
        >>> torch.allclose(pose_log(pose_exp(xi)), xi)
        True
    """
    return torch.cat([so3_log(T[..., :3, :3]), T[..., :3, 3]], dim=-1)


def pose_inverse(T: Tensor) -> Tensor:
    """``T_b_a`` from ``T_a_b`` using ``R^T`` (exact for rigid transforms, no general matrix inverse).

    Examples:
        >>> T_a_b = pose_exp(torch.tensor([0.1, 0.2, 0.3, 1.0, -2.0, 0.5], dtype=torch.float64))
        >>> torch.allclose(pose_inverse(T_a_b) @ T_a_b, torch.eye(4, dtype=torch.float64))
        True
    """
    R_inv = T[..., :3, :3].transpose(-1, -2)
    t_inv = -R_inv @ T[..., :3, 3:]
    out = torch.zeros_like(T)
    out[..., :3, :3] = R_inv
    out[..., :3, 3:] = t_inv
    out[..., 3, 3] = 1
    return out


def pose_compose(T_a_b: Tensor, T_b_c: Tensor) -> Tensor:
    """``T_a_c = T_a_b @ T_b_c`` (broadcast over leading dimensions).

    Examples:
        Frame ``c`` sits 2 m along y of ``b``, which sits 1 m along x of ``a``:

        >>> T_a_b = pose_exp(torch.tensor([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]))
        >>> T_b_c = pose_exp(torch.tensor([0.0, 0.0, 0.0, 0.0, 2.0, 0.0]))
        >>> pose_compose(T_a_b, T_b_c)[:3, 3].tolist()
        [1.0, 2.0, 0.0]
    """
    return T_a_b @ T_b_c


def pose_inverse_np(R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numpy twin of :func:`pose_inverse` on blocks: ``[R | t] -> [R^T | -R^T t]``, ``(B, 3, 3), (B, 3)``.

    Examples:
        >>> T = pose_exp(torch.tensor([[0.1, 0.2, 0.3, 1.0, -2.0, 0.5]], dtype=torch.float64))
        >>> Ri, ti = pose_inverse_np(T[:, :3, :3].numpy(), T[:, :3, 3].numpy())
        >>> inv = pose_inverse(T)
        >>> np.allclose(Ri, inv[:, :3, :3].numpy()), np.allclose(ti, inv[:, :3, 3].numpy())
        (True, True)
    """
    Ri = R.transpose(0, 2, 1)
    return Ri, -(Ri @ t[..., None])[..., 0]


def pose_inverse_np_vjp(R: np.ndarray, t: np.ndarray, G_Ri: np.ndarray, G_ti: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradient w.r.t. ``(R, t)`` of a function of :func:`pose_inverse_np` ``(R, t)`` whose gradient
    w.r.t. the inverse is ``(G_Ri (B, 3, 3), G_ti (B, 3))``.

    Examples:
        Against autograd through :func:`pose_inverse`, for the loss ``sum(G_Ri * R_inv) + sum(G_ti * t_inv)``:

        >>> T = pose_exp(torch.tensor([[0.1, 0.2, 0.3, 1.0, -2.0, 0.5]], dtype=torch.float64)).requires_grad_(True)
        >>> G = torch.randn(1, 4, 4, dtype=torch.float64)
        >>> (pose_inverse(T)[:, :3] * G[:, :3]).sum().backward()
        >>> R, t = T.detach()[:, :3, :3].numpy(), T.detach()[:, :3, 3].numpy()
        >>> G_R, G_t = pose_inverse_np_vjp(R, t, G[:, :3, :3].numpy(), G[:, :3, 3].numpy())
        >>> np.allclose(G_R, T.grad[:, :3, :3].numpy()), np.allclose(G_t, T.grad[:, :3, 3].numpy())
        (True, True)
    """
    G_R = G_Ri.transpose(0, 2, 1) - t[:, :, None] * G_ti[:, None, :]
    G_t = -(R @ G_ti[..., None])[..., 0]
    return G_R, G_t


def pose_compose_np(R_ab: np.ndarray, t_ab: np.ndarray, R_bc: np.ndarray, t_bc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numpy twin of :func:`pose_compose` on blocks: ``T_a_c = T_a_b T_b_c``, i.e.
    ``R_ac = R_ab R_bc``, ``t_ac = R_ab t_bc + t_ab``.

    Examples:
        >>> A = pose_exp(torch.tensor([[0.1, 0.2, 0.3, 1.0, -2.0, 0.5]], dtype=torch.float64))
        >>> B = pose_exp(torch.tensor([[-0.3, 0.1, 0.2, 0.0, 1.0, 2.0]], dtype=torch.float64))
        >>> R, t = pose_compose_np(A[:, :3, :3].numpy(), A[:, :3, 3].numpy(), B[:, :3, :3].numpy(), B[:, :3, 3].numpy())
        >>> np.allclose(R, (A @ B)[:, :3, :3].numpy()), np.allclose(t, (A @ B)[:, :3, 3].numpy())
        (True, True)
    """
    return R_ab @ R_bc, (R_ab @ t_bc[..., None])[..., 0] + t_ab


def pose_compose_np_vjp(
    R_ab: np.ndarray, t_ab: np.ndarray, R_bc: np.ndarray, t_bc: np.ndarray, G_R: np.ndarray, G_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gradients w.r.t. ``(R_ab, t_ab, R_bc, t_bc)`` of a function of :func:`pose_compose_np` whose
    gradient w.r.t. ``(R_ac, t_ac)`` is ``(G_R (B, 3, 3), G_t (B, 3))``.

    Examples:
        Against autograd through :func:`pose_compose`, for the loss ``sum(G_R * R_ac) + sum(G_t * t_ac)``:

        >>> A = pose_exp(torch.tensor([[0.1, 0.2, 0.3, 1.0, -2.0, 0.5]], dtype=torch.float64)).requires_grad_(True)
        >>> B = pose_exp(torch.tensor([[-0.3, 0.1, 0.2, 0.0, 1.0, 2.0]], dtype=torch.float64)).requires_grad_(True)
        >>> G = torch.randn(1, 4, 4, dtype=torch.float64)
        >>> (pose_compose(A, B)[:, :3] * G[:, :3]).sum().backward()
        >>> blocks = [x.detach().numpy() for x in (A[:, :3, :3], A[:, :3, 3], B[:, :3, :3], B[:, :3, 3])]
        >>> G_Rab, G_tab, G_Rbc, G_tbc = pose_compose_np_vjp(*blocks, G[:, :3, :3].numpy(), G[:, :3, 3].numpy())
        >>> [np.allclose(g, want.numpy()) for g, want in ((G_Rab, A.grad[:, :3, :3]), (G_tab, A.grad[:, :3, 3]),
        ...                                                 (G_Rbc, B.grad[:, :3, :3]), (G_tbc, B.grad[:, :3, 3]))]
        [True, True, True, True]
    """
    R_ab_T = R_ab.transpose(0, 2, 1)
    G_R_ab = G_R @ R_bc.transpose(0, 2, 1) + G_t[:, :, None] * t_bc[:, None, :]
    return G_R_ab, G_t, R_ab_T @ G_R, (R_ab_T @ G_t[..., None])[..., 0]


def rotation_angle(T_or_R: Tensor) -> Tensor:
    """Rotation angle in radians of ``(..., 4, 4)`` transforms or ``(..., 3, 3)`` rotations.

    Examples:
        >>> round(float(rotation_angle(so3_exp(torch.tensor([0.0, 0.5, 0.0])))), 6)
        0.5
    """
    R = T_or_R[..., :3, :3]
    sin_t = vee(R).norm(dim=-1)
    cos_t = ((R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]) - 1) * 0.5
    return torch.atan2(sin_t, cos_t)


def relative_pose_error(T_est: Tensor, T_ref: Tensor) -> tuple[Tensor, Tensor]:
    """Rotation error (rad) and translation error (m) of ``E = inv(T_ref) @ T_est``.

    Examples:
        An estimate turned 0.1 rad about z and 0.5 m off the reference:

        >>> T_est = pose_exp(torch.tensor([0.0, 0.0, 0.1, 0.3, 0.4, 0.0]))
        >>> [round(float(e), 6) for e in relative_pose_error(T_est, torch.eye(4))]
        [0.1, 0.5]
    """
    E = pose_inverse(T_ref) @ T_est
    return rotation_angle(E), E[..., :3, 3].norm(dim=-1)
