"""What :func:`docvo.correction.refine.refine_pair` (DOC) and
:func:`~docvo.correction.refine.refine_triplet` (DOC+) return, for ``B`` problems, and the
fall-back rule (:func:`keep_initial_pose`): where a correction kept its start, the result is the
caller's own matrix, bit for bit, not its ``exp(log(T))`` round trip."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor


def keep_initial_pose(T: Tensor, T_init: Tensor, fell_back: Tensor) -> Tensor:
    """``(B, 4, 4)``: ``T_init`` exactly where ``fell_back (B,)``, else ``T``, in the wider of the two
    dtypes (a float64 original survives a float32 correction).  The one statement of the rule:
    ``refine_pair`` / ``refine_triplet`` apply it to their own inputs, the method testbed
    (:func:`docvo.correction.method_interface.keep_initial`) to the caller's originals."""
    dtype = torch.promote_types(T.dtype, T_init.dtype)
    return torch.where(fell_back.reshape(-1, 1, 1).to(torch.bool), T_init.to(dtype), T.to(dtype))


@dataclass
class CorrectionResult:
    """Outcome of :func:`~docvo.correction.refine.refine_pair` for ``B`` problems (``N`` = iterations).

    Attributes:
        T: ``(B, 4, 4)`` refined ``T_prev_cur`` (the best iterate by loss); where ``fell_back``, the
            caller's ``T_prev_cur`` itself, bit for bit (:func:`keep_initial_pose`).
        xi: ``(B, 6)`` its pose vector ``(r, t)``.
        loss: ``(B,)`` energy at ``T``; ``<= loss_initial`` whenever that is finite.
        loss_initial: ``(B,)`` energy at the initial pose.
        loss_history: ``(N + 1, B)`` energy of every iterate (iterate 0 = initial pose), inf where
            non-finite.
        xi_history: ``(N + 1, B, 6)`` every iterate's pose vector.
        best_iteration: ``(B,)`` index of the returned iterate.
        fell_back: ``(B,)`` True where the initial pose is returned (no iterate improved on it, or
            its energy was not finite).
        nonfinite: ``(B,)`` True where some iterate had a non-finite energy or gradient (divergence).
        level_loss_history, level_xi_history: with a pyramid (``DOCConfig.pyramid_levels = L > 1``),
            the coarse levels' own histories, coarsest first: ``(N_l + 1, B)`` energies *at level l*
            and ``(N_l + 1, B, 6)`` poses (row 0 = the level's start); empty for one level.

    With a pyramid, ``loss_history``/``xi_history`` are ``(N_0 + 2, ...)``: row 0 = the initial pose,
    then the finest level's run (row 1 = the pose handed down by the coarse levels), all energies on
    the finest level; ``best_iteration`` indexes these rows.
    """

    T: Tensor
    xi: Tensor
    loss: Tensor
    loss_initial: Tensor
    loss_history: Tensor
    xi_history: Tensor
    best_iteration: Tensor
    fell_back: Tensor
    nonfinite: Tensor
    level_loss_history: tuple[Tensor, ...] = ()
    level_xi_history: tuple[Tensor, ...] = ()


@dataclass
class TripletResult:
    """Outcome of :func:`~docvo.correction.refine.refine_triplet`; as :class:`CorrectionResult`, for both poses.

    ``T_prev`` is the re-refined ``T_{i-2<-i-1}``, ``T_cur`` the refined ``T_{i-1<-i}`` (both the
    caller's own matrices where ``fell_back``);
    ``xi_history`` is ``(N + 1, B, 12)`` = (previous, current) pose vectors (pyramid rows as there).
    """

    T_prev: Tensor
    T_cur: Tensor
    xi_prev: Tensor
    xi_cur: Tensor
    loss: Tensor
    loss_initial: Tensor
    loss_history: Tensor
    xi_history: Tensor
    best_iteration: Tensor
    fell_back: Tensor
    nonfinite: Tensor
    level_loss_history: tuple[Tensor, ...] = ()
    level_xi_history: tuple[Tensor, ...] = ()
