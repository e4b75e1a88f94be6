"""The fused kernels as an :class:`~docvo.correction.objective.Objective`: a DOC/DOC+ energy over packed frames.

The pose chain of :class:`~docvo.correction.problem.Problem` (``(r, t) -> [R | t]``, inverses, the
DOC+ composition ``T_20 = T_10 T_21``, ``A = K [R | t]``) turns the pose vectors into the warps'
``A``; the kernels (:func:`~docvo.correction.fused.warp_losses.fused_warp_losses`) give each warp's
loss and ``dE/dA``; the chain is then run backwards.

* :meth:`FusedObjective.value_and_grad` (Adam) differentiates the chain by hand in numpy, with the
  geometry's numpy twins (:func:`docvo.geometry.so3.so3_exp_and_jacobian_np`,
  :func:`docvo.geometry.se3.pose_inverse_np` and :func:`~docvo.geometry.se3.pose_compose_np` with
  their ``_vjp``): no torch graph per iteration.  It equals autograd through the reference energy
  to round-off.
* :meth:`FusedObjective.value` (Gauss-Newton/LM acceptance, the pyramid's start) runs the same
  numpy chain without the rotation's Jacobian and the loss-only pass
  (:func:`~docvo.correction.fused.warp_losses.fused_warp_loss_values`).
* :meth:`FusedObjective.normal_equations` (Gauss-Newton/LM steps): each warp's IRLS normal equations
  in a left increment of its ``T_src_tgt`` from one kernel pass
  (:func:`~docvo.correction.fused.warp_losses.fused_normal_equations`), mapped to the pose vectors
  through the chain's Jacobian in closed form (:func:`chain_left_jacobians`).

The chain runs in float64 whatever the storage dtype (the kernels get ``A`` rounded to it), so both
routes give the kernels the same ``A`` at the same pose, and a pixel exactly at the truncation
threshold falls the same way.  The chain is numpy rather than torch because at the coarse pyramid
levels its per-call cost is what an iteration costs: torch's ``pose_exp`` took about 1.5 ms a call
at batch 1, as long as the kernels on a 104x32 level.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import Tensor

from docvo.correction.config import EnergyTerms
from docvo.correction.energy import Frame
from docvo.correction.fused.packing import FusedFrames
from docvo.correction.fused.warp_losses import fused_normal_equations, fused_warp_loss_values, fused_warp_losses, warp_thresholds
from docvo.correction.problem import Problem
from docvo.geometry.se3 import pose_compose_np, pose_compose_np_vjp, pose_inverse_np, pose_inverse_np_vjp
from docvo.geometry.so3 import skew_np, so3_exp_and_jacobian_np, so3_exp_np, so3_left_jacobian_np


class FusedObjective:
    """The energy of ``problem`` over ``frames`` (``B`` each, the problem's frame order), evaluated
    by the fused kernels; ``K (B, 3, 3)``.  CPU, float32/float64, losses ``"l1"``/``"l1_truncated"``
    (:func:`~docvo.correction.fused.warp_losses.fused_unsupported_reason`)."""

    def __init__(self, problem: Problem, frames: Sequence[Frame], K: Tensor, terms: EnergyTerms) -> None:
        self.problem, self.K, self.terms = problem, K, terms
        self.frames = FusedFrames(frames, K)
        self._K64 = K.detach().to(torch.float64).numpy()
        self._last_thresholds: tuple[bytes, np.ndarray] | None = None
        self._last_projections: tuple[bytes, np.ndarray] | None = None
        # Planes of every warp (source, target, target explainability), warp-major over the batch.
        index, explain_index = self.frames.index, self.frames.explain_index
        B = len(index[0])
        warps = problem.warps
        self._jobs = (
            np.array([index[w.src][b] for w in warps for b in range(B)], dtype=np.int64),
            np.array([index[w.tgt][b] for w in warps for b in range(B)], dtype=np.int64),
            np.array([explain_index[w.tgt][b] for w in warps for b in range(B)], dtype=np.int64),
        )

    def _chains(self, x: np.ndarray, jacobian: bool) -> tuple[list, list, list[np.ndarray], list[np.ndarray]]:
        """The pose chain at ``x (B, 6 P)`` float64, in numpy: each pose block's ``(R, dR, t)``
        (``dR = None`` unless ``jacobian``), each link's partial products along its chain, and the
        warps' rotations and translations (per link: forward, then backward), as ``problem.warps``."""
        exp = so3_exp_and_jacobian_np if jacobian else (lambda r: (so3_exp_np(r), None))
        poses = [exp(b[:, :3]) + (b[:, 3:],) for b in self.problem.blocks(x)]
        chains = []
        for link in self.problem.links:
            R, _, t = poses[link.chain[0]]
            partial = [(R, t)]
            for k in link.chain[1:]:
                R, t = pose_compose_np(R, t, poses[k][0], poses[k][2])
                partial.append((R, t))
            chains.append(partial)
        Rs, ts = [], []
        for partial in chains:
            R, t = partial[-1]
            Ri, ti = pose_inverse_np(R, t)
            Rs += [R, Ri]
            ts += [t, ti]
        return poses, chains, Rs, ts

    def _projections(self, x: np.ndarray) -> np.ndarray:
        """``A = K [R | t] (J B, 3, 4)`` float64 of every warp at ``x (B, 6 P)`` float64, warp-major
        as the jobs, kept from the last call: a Gauss-Newton / LM step linearises at the candidate
        whose energy it has just evaluated."""
        key = x.tobytes()
        if self._last_projections is None or self._last_projections[0] != key:
            with np.errstate(all="ignore"):  # a non-finite pose gives a NaN energy, not a warning
                _, _, Rs, ts = self._chains(x, jacobian=False)
            self._last_projections = (key, self._warp_matrices(Rs, ts))
        return self._last_projections[1]

    def _warp_matrices(self, Rs: list[np.ndarray], ts: list[np.ndarray]) -> np.ndarray:
        """``A = K [R_j | t_j] (J B, 3, 4)``, warp-major."""
        M = np.concatenate([np.concatenate([R, t[:, :, None]], -1) for R, t in zip(Rs, ts)], 0)
        return np.tile(self._K64, (len(Rs), 1, 1)) @ M

    def _thresholds(self, A: np.ndarray) -> np.ndarray:
        """The truncation thresholds of the warps ``A``, kept from the last call: a Gauss-Newton /
        LM step linearises at the candidate whose energy it has just evaluated, and the statistics
        pass need not run twice for one pose."""
        key = A.tobytes()
        if self._last_thresholds is None or self._last_thresholds[0] != key:
            self._last_thresholds = (key, warp_thresholds(A, self.frames, self._jobs, self.terms))
        return self._last_thresholds[1]

    def value(self, x: Tensor) -> Tensor:
        """Energy ``(B,)`` at ``x (B, 6 P)``, in ``x``'s dtype (no gradient): one loss-only pass."""
        A = self._projections(x.detach().to(torch.float64).numpy())
        J = len(self.problem.warps)
        loss = fused_warp_loss_values(A, self.frames, self._jobs, self.terms, self._thresholds(A))
        return torch.from_numpy(self.problem.combine(list(loss.reshape(J, -1)))).to(x.dtype)

    def normal_equations(self, x: Tensor, eps: float) -> tuple[Tensor, Tensor]:
        """IRLS normal equations ``H (B, P, P)``, ``g (B, P)`` of the energy at ``x (B, P)`` with the
        IRLS floor ``eps``, in ``x``'s dtype: :func:`docvo.correction.gauss_newton.normal_equations`
        with every warp's residuals, masks, truncation, weights and Jacobian in one kernel pass,
        mapped to ``x`` through :func:`chain_left_jacobians`."""
        problem = self.problem
        x64 = x.detach().to(torch.float64).numpy()
        A = self._projections(x64)
        B, J = x64.shape[0], len(problem.warps)
        K = np.tile(self._K64, (J, 1, 1))  # warp-major, as A
        Hd, gd = fused_normal_equations(A, K, self.frames, self._jobs, self.terms, eps, self._thresholds(A))
        Hd = Hd.reshape(J, B, 6, 6).transpose(1, 0, 2, 3)
        gd = gd.reshape(J, B, 6, 1).transpose(1, 0, 2, 3)
        D = chain_left_jacobians(problem, x64)  # (B, J, 6, P)
        Dt = D.transpose(0, 1, 3, 2)
        weights = np.array([w.weight for w in problem.warps])[None, :, None, None]
        H = (weights * (Dt @ Hd @ D)).sum(1)
        g = (weights * (Dt @ gd)).sum(1)[..., 0]
        return torch.from_numpy(H).to(x.dtype), torch.from_numpy(g).to(x.dtype)

    def value_and_grad(self, x: np.ndarray, grad: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Energy ``(B,)`` and its gradient ``(B, 6 P)`` (float64) at ``x (B, 6 P)``; the gradient is
        computed either way (the kernels give it with the loss) and returned unless ``grad=False``."""
        x = x.astype(np.float64)
        problem = self.problem
        poses, chains, Rs, ts = self._chains(x, jacobian=True)
        loss, G = self._warp_losses(Rs, ts)
        e = problem.combine(list(loss))
        if not grad:
            return e, None
        GR_blocks: list[np.ndarray | None] = [None] * problem.poses
        Gt_blocks: list[np.ndarray | None] = [None] * problem.poses

        def add(k: int, GR: np.ndarray, Gt: np.ndarray) -> None:
            GR_blocks[k] = GR if GR_blocks[k] is None else GR_blocks[k] + GR
            Gt_blocks[k] = Gt if Gt_blocks[k] is None else Gt_blocks[k] + Gt

        for j, (link, partial) in enumerate(zip(problem.links, chains)):
            w = link.weight
            (GR_f, Gt_f), (GR_b, Gt_b) = [(w * a, w * b) for a, b in G[2 * j : 2 * j + 2]]
            R, t = partial[-1]
            a, b = pose_inverse_np_vjp(R, t, GR_b, Gt_b)
            GR, Gt = GR_f + a, Gt_f + b
            # Back along the chain: partial[i] = partial[i - 1] @ pose[chain[i]].
            for i in range(len(link.chain) - 1, 0, -1):
                R_ab, t_ab = partial[i - 1]
                R_bc, _, t_bc = poses[link.chain[i]]
                GR, Gt, GR_k, Gt_k = pose_compose_np_vjp(R_ab, t_ab, R_bc, t_bc, GR, Gt)
                add(link.chain[i], GR_k, Gt_k)
            add(link.chain[0], GR, Gt)
        g = []
        for (_, dR, t), GR, Gt in zip(poses, GR_blocks, Gt_blocks):
            if GR is None:  # a block no link depends on
                GR, Gt = np.zeros_like(dR[:, 0]), np.zeros_like(t)
            g.append(np.concatenate([np.einsum("bij,bkij->bk", GR, dR), Gt], -1))
        return e, np.concatenate(g, -1)

    def _warp_losses(self, Rs: list[np.ndarray], ts: list[np.ndarray]) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """Losses ``(J, B)`` of the warps ``[R_j | t_j]`` and their gradients w.r.t. each ``(R_j, t_j)``."""
        A = self._warp_matrices(Rs, ts)
        loss, G = fused_warp_losses(A, self.frames, self._jobs, self.terms)
        GM = np.tile(self._K64.transpose(0, 2, 1), (len(Rs), 1, 1)) @ G  # dE/d[R | t] = K^T dE/dA
        B = Rs[0].shape[0]
        grads = [(GM[j * B : (j + 1) * B, :, :3], GM[j * B : (j + 1) * B, :, 3]) for j in range(len(Rs))]
        return loss.reshape(len(Rs), B), grads


def left_increment_jacobian(T: Tensor, D: Tensor) -> Tensor:
    """``d delta / d x (..., 6, P)``: the left increment ``delta = (rho, phi)`` of ``T (..., 4, 4)``
    (``T(x + dx) = exp(delta^) T(x)`` to first order) that each pose coordinate moves, from
    ``D = dA / dx (..., 12, P)`` of ``A = T[:3, :]`` row-major.  ``dT T^-1 = [[phi^, rho], [0, 0]]``
    gives ``phi = vee(dR R^T)`` and ``rho = dt - phi x t``."""
    dA = D.reshape(*D.shape[:-2], 3, 4, D.shape[-1])
    dR, dt = dA[..., :3, :], dA[..., 3, :]                              # (..., 3, 3, P), (..., 3, P)
    R, t = T[..., :3, :3], T[..., :3, 3]
    Om = torch.einsum("...ikp,...lk->...ilp", dR, R)                    # dR R^T per coordinate
    phi = 0.5 * torch.stack([Om[..., 2, 1, :] - Om[..., 1, 2, :], Om[..., 0, 2, :] - Om[..., 2, 0, :],
                             Om[..., 1, 0, :] - Om[..., 0, 1, :]], -2)  # (..., 3, P)
    rho = dt - torch.linalg.cross(phi, t[..., None].expand_as(phi), dim=-2)
    return torch.cat([rho, phi], -2)


def _adjoint(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``Ad(T) (B, 6, 6)`` of ``T = [R | t]`` on ``delta = (rho, phi)``: ``[[R, [t]x R], [0, R]]``."""
    B = R.shape[0]
    Ad = np.zeros((B, 6, 6))
    Ad[:, :3, :3] = R
    Ad[:, 3:, 3:] = R
    Ad[:, :3, 3:] = skew_np(t) @ R
    return Ad


def chain_left_jacobians(problem: Problem, x: np.ndarray) -> np.ndarray:
    """``(B, J, 6, P)``: for every warp of ``problem`` (in the order of ``problem.warps``), the left
    increment ``delta = (rho, phi)`` of its ``T_src_tgt`` that each coordinate of ``x (B, P)``
    float64 moves; what :func:`left_increment_jacobian` computes from autograd's ``dA/dx``, in
    closed form.

    A pose block ``(r, t) -> [R(r) | t]`` moves ``phi = vee(dR R^T)`` (a column of the left
    Jacobian, :func:`docvo.geometry.so3.so3_left_jacobian_np`), ``rho = t x phi`` per rotation
    coordinate and ``rho = e_i`` per translation coordinate; along a link's chain ``T = T_0 T_1 ...`` block ``m`` enters through ``Ad(T_0 ... T_{m-1})``, and the backward warp
    ``T^-1`` moves ``-Ad(T^-1) delta``.
    """
    blocks = problem.blocks(x)
    B, P = x.shape[0], x.shape[1]
    poses, moves = [], []
    for b in blocks:
        r, t = b[:, :3], b[:, 3:]
        Jl = so3_left_jacobian_np(r)  # column k: phi of r_k
        M = np.zeros((B, 6, 6))
        M[:, :3, :3] = skew_np(t) @ Jl  # rho = t x phi
        M[:, 3:, :3] = Jl
        M[:, :3, 3:] = np.eye(3)
        poses.append((so3_exp_np(r), t))
        moves.append(M)
    out = np.zeros((B, 2 * len(problem.links), 6, P))
    for j, link in enumerate(problem.links):
        R, t = poses[link.chain[0]]
        D = np.zeros((B, 6, P))
        D[:, :, 6 * link.chain[0] : 6 * link.chain[0] + 6] = moves[link.chain[0]]
        for k in link.chain[1:]:
            D[:, :, 6 * k : 6 * k + 6] += _adjoint(R, t) @ moves[k]
            R, t = pose_compose_np(R, t, poses[k][0], poses[k][1])
        Ri, ti = pose_inverse_np(R, t)
        out[:, 2 * j] = D
        out[:, 2 * j + 1] = -_adjoint(Ri, ti) @ D
    return out
