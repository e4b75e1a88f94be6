"""Gauss-Newton and Levenberg-Marquardt steps on the DOC energy, with analytic warp Jacobians.

The energy is the one of :mod:`docvo.correction.energy` (same masks, same truncation, same losses ``l1`` and
``l1_truncated``).  For one warp of source ``s`` into target ``t`` with ``A = T_s_t[:3, :]`` and
per-pixel, per-channel residuals ``e_pc = I_s(pi(K A X_p)) - I_t(p)``, the directional error is
``E = sum_p w_p mean_c |e_pc| / n`` (``w`` = detached masks times explainability, ``n`` = valid
count).  L1 is minimised by iteratively reweighted least squares: at the current pose every channel
residual gets the weight ``omega_pc = w_p / (C n max(|e_pc|, eps))`` and the step solves the
normal equations of ``sum omega e^2 / 2``, whose gradient is exactly ``dE`` wherever no residual is
below ``eps``.  ``eps = IRLS_EPS`` (``robust="truncation"``, the energy's own L1) or
``huber_delta`` (``robust="huber"``: the Huber IRLS weight ``min(1, delta/|e|)``, up to a constant).

Jacobian chain (all analytic, per pixel): bilinear-patch image gradient ``dI/d(u, v)`` (the exact
derivative of the four-neighbour interpolation that ``grid_sample(align_corners=True)`` evaluates;
zero across the clamp of :func:`docvo.geometry.warp.clamp_to_image`) -> projection ``d(u, v)/dq`` for
``q = A [X; 1]`` in the source frame -> ``dq/dA = [X; 1]^T`` per row of ``A``.  The 12 entries of
each warp's ``A`` are then mapped to the paper's pose vector ``(r, t)`` by a small autograd Jacobian
of the problem's pose chain (:meth:`docvo.correction.problem.Problem.warp_transforms`: pose_exp,
inverse and the DOC+ composition; exact, one ``(B, 12, P)`` matrix per warp, no manifold
re-parametrisation).

Everything is batched over ``B`` independent problems: ``H (B, P, P)``, ``g (B, P)`` with ``P = 6``
(DOC) or ``12`` (DOC+, previous pose first).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import torch
import torch.nn.functional as F
from torch import Tensor

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import Frame, warp_term
from docvo.correction.problem import Problem
from docvo.geometry.camera import project
from docvo.geometry.warp import Z_EPS, sample_bilinear

#: IRLS floor on ``|e|`` (image units) for the L1 weights ``1 / max(|e|, IRLS_EPS)``.
IRLS_EPS = 1e-3


def bilinear_gradient(image: Tensor, uv: Tensor) -> Tensor:
    """Derivative of bilinear sampling w.r.t. the sample position.

    Args:
        image: ``(B, C, H, W)`` with ``H, W >= 2``.
        uv: ``(B, N, 2)`` pixel coordinates (unclamped).

    Returns:
        ``(B, C, N, 2)`` = ``(dI/du, dI/dv)`` of the patch containing ``clamp_to_image(uv)``, zero in
        an axis where the clamp is active (as the autograd derivative of the clamp).  ``dI/du`` is the
        horizontal difference image read at the patch's left column ``u0`` and interpolated in ``v``
        (and vice versa), so both come from two bilinear samples at integer ``u0`` / ``v0``.
    """
    H, W = image.shape[-2:]
    u, v = uv[..., 0], uv[..., 1]
    uc, vc = u.clamp(0, W - 1), v.clamp(0, H - 1)
    u0 = uc.floor().clamp(max=W - 2)
    v0 = vc.floor().clamp(max=H - 2)
    dx = F.pad(image[..., 1:] - image[..., :-1], (0, 1))
    dy = F.pad(image[..., 1:, :] - image[..., :-1, :], (0, 0, 0, 1))
    gu = sample_bilinear(dx, torch.stack([u0, vc], -1)[:, None])[:, :, 0]  # (B, C, N)
    gv = sample_bilinear(dy, torch.stack([uc, v0], -1)[:, None])[:, :, 0]
    gu = gu * ((u >= 0) & (u <= W - 1))[:, None].to(image.dtype)
    gv = gv * ((v >= 0) & (v <= H - 1))[:, None].to(image.dtype)
    return torch.stack([gu, gv], dim=-1)


@dataclass(frozen=True)
class WarpLinearisation:
    """One directional error linearised in ``A = T_src_tgt[:, :3, :]`` (``N = H W`` target pixels).

    The residual Jacobian factorises per pixel: ``de_pc/dA_ij = (grad_pc @ duv_dq_p)_i * Xh_pj``.

    Attributes:
        e: ``(B, C, N)`` per-channel residuals ``warped - target``.
        grad: ``(B, C, N, 2)`` bilinear-patch image gradient ``dI_src/d(u, v)`` at the samples.
        duv_dq: ``(B, N, 2, 3)`` projection derivative w.r.t. the source-frame point ``q = A Xh``.
        Xh: ``(B, N, 4)`` homogeneous target-frame points.
        w: ``(B, N)`` the energy's detached pixel weights (0 off the valid set).
        n: ``(B,)`` valid-pixel count (>= 1), the energy's denominator.
    """

    e: Tensor
    grad: Tensor
    duv_dq: Tensor
    Xh: Tensor
    w: Tensor
    n: Tensor

    def jacobian(self) -> Tensor:
        """``(B, C, N, 12)`` residual Jacobian w.r.t. row-major ``A`` (large: for checks and plots)."""
        dI_dq = torch.einsum("bcnk,bnkj->bcnj", self.grad, self.duv_dq)  # (B, C, N, 3)
        B, C, N = self.e.shape
        return (dI_dq[..., :, None] * self.Xh[:, None, :, None, :]).reshape(B, C, N, 12)


def linearise_warp(src: Frame, tgt: Frame, T_src_tgt: Tensor, K: Tensor, terms: EnergyTerms) -> WarpLinearisation:
    """Residuals of the directional error ``E_src^tgt`` and the factors of their Jacobian.

    Args:
        src, tgt: prepared frames (``B`` problems).
        T_src_tgt: ``(B, 4, 4)`` maps target-frame points into the source frame.
        K: ``(B, 3, 3)``.
        terms: the energy's terms (masks, loss).
    """
    term = warp_term(src, tgt, T_src_tgt, K, terms)
    B, C = term.warped.shape[:2]
    X = tgt.points.points  # (B, 3, N) target frame
    Xh = torch.cat([X, torch.ones_like(X[:, :1])], dim=1)  # (B, 4, N)
    p = K @ (T_src_tgt[:, :3, :] @ Xh)  # (B, 3, N) homogeneous source pixels
    z = p[:, 2].clamp_min(Z_EPS)
    uv = project(p, Z_EPS)  # (B, 2, N)
    # d(u, v)/dp = [[1/z, 0, -u/z], [0, 1/z, -v/z]], then d/dq = d/dp @ K: row k is (K_k - uv_k K_2) / z.
    inv_z = (1 / z)[..., None]  # (B, N, 1)
    duv_dq = torch.stack([(K[:, None, k] - uv[:, k, :, None] * K[:, None, 2]) * inv_z for k in (0, 1)], dim=-2)
    return WarpLinearisation(
        e=(term.warped - tgt.image).reshape(B, C, -1),
        grad=bilinear_gradient(src.image, uv.transpose(1, 2)),
        duv_dq=duv_dq,
        Xh=Xh.transpose(1, 2),
        w=term.weight.reshape(B, -1),
        n=term.valid.flatten(1).sum(1).clamp_min(1).to(p.dtype),
    )


def normal_equations_A(
    src: Frame, tgt: Frame, T_src_tgt: Tensor, K: Tensor, terms: EnergyTerms, eps: float
) -> tuple[Tensor, Tensor]:
    """IRLS normal equations of one directional error in ``A``: ``H (B, 12, 12)``, ``g (B, 12)``,
    eagerly (the reference of the fused pass, :meth:`docvo.correction.fused.bridge.FusedObjective.normal_equations`).

    ``g`` is the gradient of the error (the energy's, where no residual is below ``eps``) and ``H``
    the Gauss-Newton matrix ``sum omega J J^T`` with ``omega = w / (C n max(|e|, eps))``, formed
    without the per-residual Jacobian: per pixel ``S = sum_c omega g g^T (2 x 2)``, then
    ``G = duv_dq^T S duv_dq (3 x 3)`` and ``H = sum_p G (x) Xh Xh^T``, with one batched PyTorch
    product.
    """
    lin = linearise_warp(src, tgt, T_src_tgt, K, terms)
    B, C, N = lin.e.shape
    omega = lin.w[:, None] / (C * lin.n[:, None, None] * lin.e.abs().clamp_min(eps))  # (B, C, N)
    gu, gv = lin.grad[..., 0], lin.grad[..., 1]
    # S = [[S_uu, S_uv], [S_uv, S_vv]] and s = (s_u, s_v) per pixel, (B, N, 1) each.
    S_uu, S_uv, S_vv = ((omega * a * b).sum(1)[..., None] for a, b in ((gu, gu), (gu, gv), (gv, gv)))
    s_u, s_v = ((omega * lin.e * a).sum(1)[..., None] for a in (gu, gv))
    q_u, q_v = lin.duv_dq[..., 0, :], lin.duv_dq[..., 1, :]  # (B, N, 3) rows of duv_dq
    m_u, m_v = S_uu * q_u + S_uv * q_v, S_uv * q_u + S_vv * q_v  # rows of S duv_dq
    G = q_u[..., :, None] * m_u[..., None, :] + q_v[..., :, None] * m_v[..., None, :]  # (B, N, 3, 3)
    outer = (lin.Xh[..., :, None] * lin.Xh[..., None, :]).reshape(B, N, 16)
    H = (G.reshape(B, N, 9).transpose(1, 2) @ outer).reshape(B, 3, 3, 4, 4).permute(0, 1, 3, 2, 4).reshape(B, 12, 12)
    g = ((s_u * q_u + s_v * q_v).transpose(1, 2) @ lin.Xh).reshape(B, 12)
    return H, g


def warps_jacobian(problem: Problem, x: Tensor) -> Tensor:
    """``d A_j / d x`` per problem for the warps ``j`` of ``problem`` (``A_j`` = top ``3 x 4`` rows of
    ``T_src_tgt``, row-major) at ``x (B, P)``: ``(B, J, 12, P)``, by autograd through
    :meth:`~docvo.correction.problem.Problem.warp_transforms` (problems are independent, so the
    Jacobian of the batch sum is the per-problem Jacobian)."""
    x = x.detach()

    def top(y: Tensor) -> Tensor:
        return torch.stack(problem.warp_transforms(y), dim=1)[..., :3, :].reshape(y.shape[0], -1).sum(0)

    jac = torch.autograd.functional.jacobian(top, x, vectorize=True)  # (J * 12, B, P)
    return jac.permute(1, 0, 2).reshape(x.shape[0], -1, 12, x.shape[1])


def normal_equations(
    x: Tensor,
    problem: Problem,
    frames: Sequence[Frame],
    K: Tensor,
    terms: EnergyTerms,
    eps: float,
) -> tuple[Tensor, Tensor]:
    """Normal equations of ``problem``'s energy in the pose vectors ``x (B, P)``: ``H (B, P, P)``,
    ``g (B, P)``, the weighted sum over its warps of ``D^T H_A D`` and ``D^T g_A`` with ``D`` =
    :func:`warps_jacobian`, eagerly; ``frames`` in the problem's order.
    """
    with torch.no_grad():
        T = torch.stack(problem.warp_transforms(x), dim=1)  # (B, J, 4, 4)
    D = warps_jacobian(problem, x)  # (B, J, 12, P)
    P = x.shape[1]
    H = x.new_zeros(x.shape[0], P, P)
    g = x.new_zeros(x.shape[0], P)
    with torch.no_grad():
        for k, w in enumerate(problem.warps):
            H_A, g_A = normal_equations_A(frames[w.src], frames[w.tgt], T[:, k], K, terms, eps)
            Dk = D[:, k]
            H = H + w.weight * Dk.transpose(1, 2) @ H_A @ Dk
            g = g + w.weight * (Dk.transpose(1, 2) @ g_A[..., None])[..., 0]
    return H, g


def linearisation(problem: Problem, frames: Sequence[Frame], K: Tensor, config: DOCConfig,
                  objective: object = None) -> Callable[[Tensor], tuple[Tensor, Tensor]]:
    """``x (B, P) -> (H, g)``, the normal equations that ``config`` asks for: IRLS floor
    ``huber_delta`` (``robust="huber"``) or :data:`IRLS_EPS`; one fused pass per warp where
    ``objective`` is the fused energy (:class:`~docvo.correction.fused.bridge.FusedObjective`,
    ``backend`` auto or fused), else :func:`normal_equations` eagerly (``backend="autograd"``: the
    reference)."""
    from docvo.correction.fused.bridge import FusedObjective

    eps = config.huber_delta if config.robust == "huber" else IRLS_EPS
    if isinstance(objective, FusedObjective):
        return lambda x: objective.normal_equations(x, eps)
    terms = config.terms
    return lambda x: normal_equations(x, problem, frames, K, terms, eps)


def damped_iterations(
    energy: Callable[[Tensor], Tensor],
    linearise: Callable[[Tensor], tuple[Tensor, Tensor]],
    x0: Tensor,
    iterations: int,
    marquardt: bool,
    lambda0: float,
    up: float,
    down: float,
    extra_damping: Tensor,
) -> tuple[Tensor, Tensor, Tensor]:
    """Gauss-Newton (``marquardt=False``) or Levenberg-Marquardt iterations from ``x0 (B, P)``.

    Step: ``(H + (lambda + extra_damping) diag(H) + rho I) dx = -g`` with ``rho`` a ``1e-9``
    relative ridge (so an unobserved coordinate does not move).  ``extra_damping (P,)`` is a fixed
    extra Marquardt damping per coordinate (DOC+'s previous pose).  GN: ``lambda = 0`` and every
    finite step is taken.  LM: a step is accepted only if ``energy`` strictly decreases; then
    ``lambda *= down``, else the pose stays and ``lambda *= up``.  A non-finite step or candidate
    energy is never taken (and is flagged).

    Returns ``loss_history (N + 1, B)`` (inf where non-finite), ``param_history (N + 1, B, P)`` and
    ``nonfinite (B,)``.
    """
    with torch.no_grad():
        x = x0.detach().clone()
        B, P = x.shape
        e = energy(x)
        nonfinite = ~torch.isfinite(e)
        e = torch.where(nonfinite, torch.full_like(e, float("inf")), e)
        losses, history = [e.clone()], [x.clone()]
        lam = torch.full((B,), lambda0 if marquardt else 0.0, dtype=x.dtype, device=x.device)
        H = g = None
        moved = torch.ones(B, dtype=torch.bool, device=x.device)
        for _ in range(iterations):
            if moved.any():
                H, g = linearise(x)
            diag = torch.diagonal(H, dim1=-2, dim2=-1)
            ridge = 1e-9 * diag.mean(-1, keepdim=True) + torch.finfo(x.dtype).tiny
            damp = (lam[:, None] + extra_damping) * diag + ridge
            step = -torch.linalg.solve(H + torch.diag_embed(damp), g[..., None])[..., 0]
            ok = torch.isfinite(step).all(-1)
            cand = x + torch.where(ok[:, None], step, torch.zeros_like(step))
            e_c = energy(cand)
            ok &= torch.isfinite(e_c)
            nonfinite |= ~ok
            accept = ok & (e_c < e) if marquardt else ok
            if marquardt:
                lam = torch.where(accept, lam * down, lam * up)
            moved = accept
            x = torch.where(accept[:, None], cand, x)
            e = torch.where(accept, e_c, e)
            losses.append(e.clone())
            history.append(x.clone())
    return torch.stack(losses), torch.stack(history), nonfinite
