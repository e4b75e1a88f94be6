"""What the correction guarantees about its result: the best iterate, never a non-finite pose, and
never a pose that lost the overlap it started with.

An optimiser's run is a :class:`Trace`; :func:`best_iterate` keeps the earliest iterate of least
energy (iterate 0 is the start, so the result is never worse than the start, and non-finite
energies are recorded as inf, so a diverged iterate is never returned); :func:`refuse_lost_overlap`
returns the start instead where the best iterate moved the scene out of view.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import torch
from torch import Tensor

from docvo.correction.energy import Frame
from docvo.correction.fused.kernels import NUMBA_AVAILABLE
from docvo.correction.fused.warp_losses import fused_valid_counts
from docvo.correction.problem import Problem
from docvo.geometry.warp import project_to_source

#: A returned pose must keep at least this fraction of the starting overlap (pixels with depth that
#: land inside the other image, worst warp of the energy), else the start is returned, flagged
#: ``fell_back``.  The energy is a mean over valid pixels, so an iterate that moves every point out
#: of view scores 0 and would otherwise win; a genuine correction changes the overlap by a few
#: per cent at most.
MIN_OVERLAP_RATIO = 0.5
#: Grid step of the overlap count on the CPU (pixels, each direction).
OVERLAP_STRIDE = 4


@dataclass
class Trace:
    """One optimisation of ``B`` problems over ``N`` iterations (``P`` parameters each).

    Attributes:
        loss_history: ``(N + 1, B)`` energy of every iterate (row 0 = the start), inf where not finite.
        param_history: ``(N + 1, B, P)`` every iterate.
        best_iteration: ``(B,)`` row of the returned iterate.
        best_params: ``(B, P)`` the returned iterate.
        nonfinite: ``(B,)`` True where some iterate had a non-finite energy, pose or gradient.
        level_loss_history, level_param_history: coarse pyramid levels' own histories, coarsest
            first (empty for one level; :mod:`docvo.correction.coarse_to_fine`).
    """

    loss_history: Tensor
    param_history: Tensor
    best_iteration: Tensor
    best_params: Tensor
    nonfinite: Tensor
    level_loss_history: tuple[Tensor, ...] = ()
    level_param_history: tuple[Tensor, ...] = ()


def best_iterate(loss_history: Tensor, param_history: Tensor, nonfinite: Tensor) -> Trace:
    """The :class:`Trace` of ``loss_history (N + 1, B)`` / ``param_history (N + 1, B, P)`` with its
    best iterate: the earliest of least energy (``argmin`` returns the first minimum, so ties keep
    the start)."""
    best = loss_history.argmin(0)
    best_params = param_history[best, torch.arange(best.shape[0], device=best.device)]
    return Trace(loss_history, param_history, best, best_params, nonfinite)


def overlap(frames: Sequence[Frame], problem: Problem, x: Tensor) -> Tensor:
    """``(B,)`` smallest, over the warps of ``problem`` at ``x (B, 6 P)``, of the number of target
    pixels with depth whose projection lies inside the source image.

    On the CPU the pixels are counted on a grid of every :data:`OVERLAP_STRIDE`-th pixel, all warps
    in one parallel kernel: the count only enters a ratio against :data:`MIN_OVERLAP_RATIO`, and
    the full count cost about 1 ms per warp at 832x256.
    """
    poses = torch.stack(problem.warp_transforms(x), dim=1)  # (B, J, 4, 4)
    B, J = poses.shape[:2]
    targets = [frames[w.tgt] for w in problem.warps]
    if NUMBA_AVAILABLE and targets[0].depth.device.type == "cpu":
        depth = torch.cat([tgt.depth.expand(B, -1, -1, -1) for tgt in targets])
        K = torch.cat([tgt.K.expand(B, 3, 3) for tgt in targets])
        T = poses.transpose(0, 1).reshape(J * B, 4, 4)
        return fused_valid_counts(depth, K, T, OVERLAP_STRIDE).reshape(J, B).min(dim=0).values
    counts = []
    for tgt, T in zip(targets, poses.unbind(1)):
        _, _, valid = project_to_source(tgt.points, T, tgt.K)
        counts.append(valid.flatten(1).sum(1))
    return torch.stack(counts, dim=1).min(dim=1).values


def refuse_lost_overlap(trace: Trace, x0: Tensor, frames: Sequence[Frame], problem: Problem) -> Trace:
    """``trace`` with the start (iteration 0, ``x0 (B, 6 P)``) as its result wherever the best iterate
    kept less than :data:`MIN_OVERLAP_RATIO` of the start's :func:`overlap`."""
    with torch.no_grad():
        start = overlap(frames, problem, x0)
        best = overlap(frames, problem, trace.best_params)
    lost = best < MIN_OVERLAP_RATIO * start
    if not bool(lost.any()):
        return trace
    return replace(
        trace,
        best_iteration=torch.where(lost, torch.zeros_like(trace.best_iteration), trace.best_iteration),
        best_params=torch.where(lost[:, None], x0, trace.best_params),
    )
