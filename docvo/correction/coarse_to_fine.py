"""Run the configured optimiser on one pyramid level, or coarse-to-fine over all of them.

:func:`minimise` runs ``DOCConfig.optimizer`` on one level (:func:`docvo.correction.adam.adam` or
:func:`docvo.correction.gauss_newton.damped_iterations`) and keeps the best iterate.
:func:`coarse_to_fine` runs it on the levels of :mod:`docvo.correction.pyramid`, coarsest first:
each level starts from the previous level's best iterate by that level's energy, and the returned
trace is on the finest level, whose energy picks the result among the start and the finest
iterates, so a pyramid is never worse at full resolution than its start.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable, NamedTuple

import numpy as np
import torch
from torch import Tensor

from docvo.correction.adam import adam
from docvo.correction.config import DOCConfig
from docvo.correction.gauss_newton import damped_iterations
from docvo.correction.guards import Trace, best_iterate
from docvo.correction.objective import Objective
from docvo.correction.problem import POSE_SIZE, Problem


class Level(NamedTuple):
    """One pyramid level's problem: its objective and the normal equations ``linearise(x (B, P))
    -> (H (B, P, P), g (B, P))`` of the second-order optimisers."""

    objective: Objective
    linearise: Callable[[Tensor], tuple[Tensor, Tensor]]


def adam_rates(problem: Problem, config: DOCConfig) -> np.ndarray:
    """Per-coordinate Adam rates ``(6 P,)``: ``lr`` on ``r`` and ``lr_translation`` (or ``lr``) on
    ``t``, each times the pose block's rate scale."""
    lr_t = config.lr if config.lr_translation is None else config.lr_translation
    return np.concatenate([np.concatenate([np.full(3, float(config.lr * s)), np.full(3, float(lr_t * s))]) for s in problem.rate_scales])


def extra_damping(problem: Problem, x: Tensor) -> Tensor:
    """Fixed extra Marquardt damping ``(6 P,)`` of the second-order optimisers, ``1 / scale - 1`` per
    pose block: were the blocks decoupled, a block's step is then ``scale`` times its Gauss-Newton
    step, as Adam's rate scales its steps (DOC+'s previous pose)."""
    return torch.cat([x.new_full((POSE_SIZE,), 1 / s - 1) for s in problem.rate_scales])


def minimise(level: Level, x0: Tensor, iterations: int, problem: Problem, config: DOCConfig) -> Trace:
    """Run ``config.optimizer`` for ``iterations`` steps on ``level`` from ``x0 (B, 6 P)`` and keep the
    best iterate (:func:`docvo.correction.guards.best_iterate`)."""
    if config.optimizer == "adam":
        histories = adam(level.objective, x0, adam_rates(problem, config), iterations, config.betas, config.eps)
    else:
        histories = damped_iterations(
            level.objective.value,
            level.linearise,
            x0,
            iterations,
            marquardt=config.optimizer == "levenberg-marquardt",
            lambda0=config.lm_lambda0,
            up=config.lm_up,
            down=config.lm_down,
            extra_damping=extra_damping(problem, x0),
        )
    return best_iterate(*histories)


def coarse_to_fine(make_level: Callable[[int], Level], x0: Tensor, problem: Problem, config: DOCConfig) -> Trace:
    """Run ``config.optimizer`` on pyramid levels ``config.pyramid_levels - 1`` (coarsest) down to 0.

    ``make_level(l)`` builds level ``l``'s problem, ``x0 (B, 6 P)`` is the start.  The returned trace
    is on level 0: row 0 = ``x0``, then level 0's own history (its row 0 = the hand-off from the
    coarse levels), so the best iterate is chosen by the finest energy among the start and the
    finest iterates.  One level is exactly :func:`minimise`.
    """
    its = config.level_iterations
    levels = config.pyramid_levels
    if levels == 1:
        return minimise(make_level(0), x0, its[-1], problem, config)
    x = x0
    nonfinite = torch.zeros(x0.shape[0], dtype=torch.bool, device=x0.device)
    coarse_losses, coarse_params = [], []
    for level, n in zip(range(levels - 1, 0, -1), its[:-1]):
        tr = minimise(make_level(level), x, n, problem, config)
        nonfinite |= tr.nonfinite
        coarse_losses.append(tr.loss_history)
        coarse_params.append(tr.param_history)
        x = tr.best_params
    finest = make_level(0)
    tr = minimise(finest, x, its[-1], problem, config)
    x0 = x0.detach()
    with torch.no_grad():
        e0 = finest.objective.value(x0).detach()
    ok = torch.isfinite(e0) & torch.isfinite(x0).all(-1)
    e0 = torch.where(ok, e0, torch.full_like(e0, float("inf")))
    out = best_iterate(
        torch.cat([e0[None], tr.loss_history]), torch.cat([x0[None], tr.param_history]), nonfinite | tr.nonfinite | ~ok
    )
    return replace(out, level_loss_history=tuple(coarse_losses), level_param_history=tuple(coarse_params))
