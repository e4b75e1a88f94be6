"""The claims of the pair presets (basin, masks, sweeps, lr, optimizers) as the issue-32 policy
wants them: margins are absolute constants declared beside the claims (judging data scaled or
shifted leaves every margin as declared), and each preset's tests form ONE family (Holm over all of
them, whatever the scenes, rows or equal-time tests)."""

import numpy as np
import pytest

from docvo.study.presets.basin.report import CLAIMS as BASIN
from docvo.study.presets.learning_rate.cell import rates
from docvo.study.presets.learning_rate.report import choice_claims
from docvo.study.presets.masks.report import CLAIMS as MASKS, scene_tests
from docvo.study.presets.optimizers.report import ADAM_ROWS, CLAIMS as OPTIMIZERS, EQUAL_TIME_CLAIMS, EQUAL_TIME_ROWS, equal_time_tests
from docvo.study.presets.sweeps.report import CLAIMS as SWEEPS
from docvo.study.report import judge_claims

LR = choice_claims("lr=0.005", rates())


def _summary(labels, scenes=("street",), cells=6, scale=1.0, shift=0.0):
    """Per-cell success rates, row j a little above row j-1 and noisy, times ``scale`` plus ``shift``."""
    rng = np.random.default_rng(7)
    keys = [(sc, f"{sc}-seed{i}") for sc in scenes for i in range(cells)]
    out = {}
    for j, label in enumerate(dict.fromkeys(labels)):
        v = np.clip(0.3 + 0.01 * j + 0.05 * rng.standard_normal(len(keys)), 0, 1) * scale + shift
        out[label] = {"trials": 64 * len(keys), "cells": {k: {"scene": sc, "success_rate": float(x)} for (sc, k), x in zip(keys, v)}}
    return out


def _rows(claims):
    return [r for c in claims for r in (c.treatment, c.baseline)]


def _seconds(summary):
    """Adam rows 1-4 s per cell, the second-order rows 2.5 s: every cell usable."""
    keys = list(next(iter(summary.values()))["cells"])
    out = {a: dict.fromkeys(keys, float(j + 1)) for j, a in enumerate(ADAM_ROWS)}
    return {**out, **{row: dict.fromkeys(keys, 2.5) for row in EQUAL_TIME_ROWS}}


def _verdicts(preset, scale=1.0, shift=0.0):
    """The preset's family as its report builds it, on synthetic per-cell rates."""
    if preset == "basin":
        return judge_claims(_summary(_rows(BASIN), ("street", "room"), scale=scale, shift=shift), BASIN), BASIN, 3
    if preset == "masks":
        summary = _summary(_rows(MASKS), ("street", "street-occluders", "street-traffic"), scale=scale, shift=shift)
        return judge_claims(summary, (), scene_tests(summary, MASKS)), MASKS, 6
    if preset == "sweeps":
        return judge_claims(_summary(_rows(SWEEPS), scale=scale, shift=shift), SWEEPS), SWEEPS, 2
    if preset == "lr":
        return judge_claims(_summary(list(rates()), scale=scale, shift=shift), LR), LR, 7
    summary = _summary([*_rows(OPTIMIZERS), *ADAM_ROWS, *EQUAL_TIME_ROWS], scale=scale, shift=shift)
    return judge_claims(summary, OPTIMIZERS, equal_time_tests(summary, _seconds(summary))), OPTIMIZERS + EQUAL_TIME_CLAIMS, 4


PRESETS = ("basin", "masks", "sweeps", "lr", "optimizers")


@pytest.mark.parametrize("preset", PRESETS)
def test_margins_are_the_declared_constants_whatever_the_data(preset):
    """Judged on the data, on the data halved, and shifted by 0.3, every verdict carries the margin
    declared with its claim (2 points for a superiority claim, 5 or 2 for non-inferiority)."""
    declared = {c.name: c.margin for c in _verdicts(preset)[1]}
    margins = [[(v["claim"], v["margin"]) for v in _verdicts(preset, scale, shift)[0]] for scale, shift in ((1, 0), (0.5, 0), (1, 0.3))]
    assert margins[0] == margins[1] == margins[2]
    assert all(m == declared[name] for name, m in margins[0])
    assert {round(m, 9) for _, m in margins[0]} <= {0.02, 0.05}


@pytest.mark.parametrize("preset", PRESETS)
def test_one_family_spans_the_preset(preset):
    """Every test of the preset (claims x scenes, rates, equal-time rows) is primary, Holm-adjusted,
    and counts the whole family as its size."""
    verdicts, _, size = _verdicts(preset)
    assert len(verdicts) == size
    assert {(v["role"], v["adjustment"], v["family_size"]) for v in verdicts} == {("primary", "holm", size)}
