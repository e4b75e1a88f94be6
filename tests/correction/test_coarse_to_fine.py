"""Contracts of docvo.correction.coarse_to_fine on toy levels: quadratic energies with a known
minimum per level, so that what each level starts from and what the result is chosen by can be
read off exactly (no images).  Coarse-to-fine DOC on rendered planes is in
tests/property/test_coarse_to_fine_properties.py."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import Tensor

from docvo.correction.coarse_to_fine import Level, adam_rates, coarse_to_fine, extra_damping, minimise
from docvo.correction.config import OPTIMIZERS, DOCConfig
from docvo.correction.problem import pair_problem, triplet_problem


class Quadratic:
    """The objective ``sum(w (x - c)^2)`` per row of ``x (B, P)``, minimum at ``c (P,)``."""

    def __init__(self, c: Tensor, w: float = 1.0) -> None:
        self.c, self.w = c, w

    def value(self, x: Tensor) -> Tensor:
        return (self.w * (x - self.c) ** 2).sum(-1)

    def value_and_grad(self, x: np.ndarray, grad: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        c = self.c.numpy().astype(x.dtype)
        return (self.w * (x - c) ** 2).sum(-1), (2 * self.w * (x - c) if grad else None)

    def level(self) -> Level:
        def linearise(x: Tensor) -> tuple[Tensor, Tensor]:
            P = x.shape[-1]
            return 2 * self.w * torch.eye(P, dtype=x.dtype).expand(x.shape[0], P, P), 2 * self.w * (x - self.c)

        return Level(self, linearise)


def _levels(minima: list[float], calls: list[int] | None = None):
    """``make_level(l)`` for levels whose energies have their minimum at ``minima[l]`` (all six
    coordinates), recording the order in which levels are built in ``calls``."""
    objectives = [Quadratic(torch.full((6,), m, dtype=torch.float64)) for m in minima]

    def make_level(level: int) -> Level:
        if calls is not None:
            calls.append(level)
        return objectives[level].level()

    return make_level


X0 = torch.full((2, 6), 0.5, dtype=torch.float64)


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_one_level_is_exactly_minimise(optimizer):
    """``pyramid_levels = 1`` is :func:`minimise` on level 0, bit for bit, with no coarse histories."""
    cfg = DOCConfig(optimizer=optimizer, iterations=4, lr=0.1)
    a = coarse_to_fine(_levels([0.0]), X0, pair_problem(), cfg)
    b = minimise(_levels([0.0])(0), X0, 4, pair_problem(), cfg)
    assert torch.equal(a.loss_history, b.loss_history) and torch.equal(a.param_history, b.param_history)
    assert a.level_loss_history == () and a.level_param_history == ()


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_levels_run_coarsest_first_each_from_the_previous_levels_best_iterate(optimizer):
    """Three levels are built once each, coarsest (2) first; each starts where the level above it
    ended (its best iterate), the coarsest from ``x0``; the trace keeps their histories coarsest first
    with ``pyramid_iterations`` + 1 rows each."""
    calls: list[int] = []
    cfg = DOCConfig(optimizer=optimizer, pyramid_levels=3, pyramid_iterations=(3, 2, 4), lr=0.1)
    tr = coarse_to_fine(_levels([0.0, 0.1, 0.2], calls), X0, pair_problem(), cfg)
    assert calls == [2, 1, 0]
    (l2_loss, l1_loss), (l2, l1) = tr.level_loss_history, tr.level_param_history
    assert l2.shape == (4, 2, 6) and l1.shape == (3, 2, 6) and l2_loss.shape == (4, 2) and l1_loss.shape == (3, 2)
    assert torch.equal(l2[0], X0)
    assert torch.equal(l1[0], l2[l2_loss.argmin(0), torch.arange(2)])
    assert torch.equal(tr.param_history[1], l1[l1_loss.argmin(0), torch.arange(2)])  # the finest level's start


def test_the_trace_is_on_the_finest_level_with_the_start_as_row_zero():
    """Row 0 is ``x0`` with the finest energy at ``x0``; then the finest level's own history (its
    row 0 the hand-off): ``pyramid_iterations[-1] + 2`` rows."""
    cfg = DOCConfig(pyramid_levels=2, pyramid_iterations=(3, 5), lr=0.1)
    tr = coarse_to_fine(_levels([0.0, 0.3]), X0, pair_problem(), cfg)
    assert tr.loss_history.shape == (7, 2) and tr.param_history.shape == (7, 2, 6)
    assert torch.equal(tr.param_history[0], X0)
    assert torch.allclose(tr.loss_history[0], ((X0 - 0.0) ** 2).sum(-1))


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_a_coarse_level_that_leads_away_cannot_make_the_result_worse_than_the_start(optimizer):
    """The coarse level's minimum (5) lies far from the finest one (0) and the finest level gets
    no iteration: every finest iterate is worse than ``x0`` by the finest energy, so the result is
    ``x0`` (best iteration 0)."""
    cfg = DOCConfig(optimizer=optimizer, pyramid_levels=2, pyramid_iterations=(20, 0), lr=0.5)
    tr = coarse_to_fine(_levels([0.0, 5.0]), X0, pair_problem(), cfg)
    assert (tr.level_param_history[0][-1] > 1.0).all()  # the coarse level did lead away
    assert tr.best_iteration.tolist() == [0, 0] and torch.equal(tr.best_params, X0)


def test_a_non_finite_start_is_never_the_result_and_is_flagged():
    """Where the finest energy at ``x0`` is not finite, the start cannot be chosen (its energy
    counts as inf) and the row is flagged ``nonfinite``; the other row is unaffected."""

    class NanAtStart(Quadratic):
        def value(self, x: Tensor) -> Tensor:
            e = super().value(x)
            return torch.where((x == 0.5).all(-1) & (torch.arange(x.shape[0]) == 1), torch.nan, e)

    finest = NanAtStart(torch.zeros(6, dtype=torch.float64))
    make_level = lambda level: finest.level() if level == 0 else Quadratic(torch.zeros(6, dtype=torch.float64)).level()  # noqa: E731
    tr = coarse_to_fine(make_level, X0, pair_problem(), DOCConfig(pyramid_levels=2, pyramid_iterations=(2, 2), lr=0.1))
    assert tr.loss_history[0].tolist()[1] == float("inf") and tr.nonfinite.tolist() == [False, True]
    assert tr.best_iteration[1] > 0


def test_adam_rates_put_lr_on_rotation_and_lr_translation_on_translation_scaled_per_block():
    """``(6 P,)`` rates: ``lr`` on ``r``, ``lr_translation`` on ``t``, times each block's rate scale
    (DOC+: the previous pose ``prev_lr_scale``)."""
    cfg = DOCConfig(lr=0.01, lr_translation=0.05, prev_lr_scale=0.1)
    np.testing.assert_allclose(adam_rates(pair_problem(), cfg), [0.01] * 3 + [0.05] * 3)
    np.testing.assert_allclose(adam_rates(triplet_problem(cfg.alpha, cfg.prev_lr_scale), cfg),
                               [0.001] * 3 + [0.005] * 3 + [0.01] * 3 + [0.05] * 3)
    np.testing.assert_allclose(adam_rates(pair_problem(), DOCConfig(lr=0.01)), [0.01] * 6)  # lr_translation None: lr


def test_extra_damping_is_one_over_the_rate_scale_minus_one_per_block():
    """DOC has no extra damping; DOC+ damps the previous pose by ``1 / prev_lr_scale - 1`` (9 at the
    paper's 0.1), in the parameters' dtype."""
    x = torch.zeros(1, 12, dtype=torch.float32)
    assert torch.equal(extra_damping(pair_problem(), x[:, :6]), torch.zeros(6))
    d = extra_damping(triplet_problem(0.5, 0.1), x)
    assert d.dtype == torch.float32 and torch.allclose(d, torch.tensor([9.0] * 6 + [0.0] * 6))
