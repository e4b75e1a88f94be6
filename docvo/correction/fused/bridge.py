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
* :meth:`FusedObjective.value` (Gauss-Newton/LM acceptance, the pyramid's start) builds the chain
  with the torch :func:`~docvo.geometry.se3.pose_exp`.

Both chains run in float64 whatever the storage dtype (the kernels get ``A`` rounded to it), so
the two agree to float64 round-off and a pixel exactly at the truncation threshold falls the same
way.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import Tensor

from docvo.correction.config import EnergyTerms
from docvo.correction.energy import Frame
from docvo.correction.fused.packing import FusedFrames
from docvo.correction.fused.warp_losses import fused_warp_losses
from docvo.correction.problem import Problem
from docvo.geometry.se3 import pose_compose_np, pose_compose_np_vjp, pose_inverse_np, pose_inverse_np_vjp
from docvo.geometry.so3 import so3_exp_and_jacobian_np


class FusedObjective:
    """The energy of ``problem`` over ``frames`` (``B`` each, the problem's frame order), evaluated
    by the fused kernels; ``K (B, 3, 3)``.  CPU, float32/float64, losses ``"l1"``/``"l1_truncated"``
    (:func:`~docvo.correction.fused.warp_losses.fused_unsupported_reason`)."""

    def __init__(self, problem: Problem, frames: Sequence[Frame], K: Tensor, terms: EnergyTerms) -> None:
        self.problem, self.K, self.terms = problem, K, terms
        self.frames = FusedFrames(frames, K)
        self._K64 = K.detach().to(torch.float64).numpy()
        # Planes of every warp (source, target, target explainability), warp-major over the batch.
        index, explain_index = self.frames.index, self.frames.explain_index
        B = len(index[0])
        warps = problem.warps
        self._jobs = (
            np.array([index[w.src][b] for w in warps for b in range(B)], dtype=np.int64),
            np.array([index[w.tgt][b] for w in warps for b in range(B)], dtype=np.int64),
            np.array([explain_index[w.tgt][b] for w in warps for b in range(B)], dtype=np.int64),
        )

    def value(self, x: Tensor) -> Tensor:
        """Energy ``(B,)`` at ``x (B, 6 P)``, in ``x``'s dtype (no gradient)."""
        T = torch.cat(self.problem.warp_transforms(x.detach().to(torch.float64)), 0)  # (J B, 4, 4)
        J = len(self.problem.warps)
        A = self.K.to(T.dtype).repeat(J, 1, 1) @ T[:, :3, :]
        loss, _ = fused_warp_losses(np.ascontiguousarray(A.numpy(), dtype=np.float64), self.frames, self._jobs, self.terms)
        e = torch.from_numpy(loss).to(A.dtype).reshape(J, -1)
        return self.problem.combine(list(e)).to(x.dtype)

    def value_and_grad(self, x: np.ndarray, grad: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Energy ``(B,)`` and its gradient ``(B, 6 P)`` (float64) at ``x (B, 6 P)``; the gradient is
        computed either way (the kernels give it with the loss) and returned unless ``grad=False``."""
        x = x.astype(np.float64)
        problem = self.problem
        poses = [so3_exp_and_jacobian_np(b[:, :3]) + (b[:, 3:],) for b in problem.blocks(x)]  # (R, dR, t)
        # Forward through each link's chain, keeping the partial products for the way back.
        chains = []
        for link in problem.links:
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
        K = self._K64
        M = np.concatenate([np.concatenate([R, t[:, :, None]], -1) for R, t in zip(Rs, ts)], 0)
        A = np.tile(K, (len(Rs), 1, 1)) @ M
        loss, G = fused_warp_losses(A, self.frames, self._jobs, self.terms)
        GM = np.tile(K.transpose(0, 2, 1), (len(Rs), 1, 1)) @ G  # dE/d[R | t] = K^T dE/dA
        B = Rs[0].shape[0]
        grads = [(GM[j * B : (j + 1) * B, :, :3], GM[j * B : (j + 1) * B, :, 3]) for j in range(len(Rs))]
        return loss.reshape(len(Rs), B), grads
