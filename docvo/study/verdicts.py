"""Verdicts on the paper's claims, by one stated rule (:data:`RULE`) over cells, with margins that
count and multiplicity control.

A :class:`Claim` says that one row of a study (``treatment``) is better than another (``baseline``)
on a metric, in the paper's direction (``better``), by at least ``margin`` to count
(``kind="superiority"``), or that it is about as good: not worse by ``margin`` or more
(``kind="non-inferiority"``).  The margin is absolute, in the metric's units, and declared in code
beside the claim before the confirmatory run; it is never computed from the data it judges.
``primary`` marks the one metric a claim is decided on; the other metrics are secondary.

The evidence is the paired difference by cell (:class:`ClaimTest`: the two rows' per-cell values
and each cell's scene as a stratum), oriented so that positive means "as the paper says".  A preset
judges its claims as one *family* (:func:`judge_family`): Holm's step-down adjustment over the
family's primary tests, Benjamini-Hochberg (``scipy.stats.false_discovery_control``) over its
secondary ones, and the verdict of :func:`verdict` from the adjusted p-values and the intervals.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from scipy import stats

from docvo.study.intervals import CONFIDENCE, EXACT_SIGN_FLIP_CELLS, Interval, as_strata, differences, sign_flip_test, t_interval, t_test

#: The family-wise error rate of the primary verdicts (and the false discovery rate of the
#: secondary ones).
ALPHA = 0.05

#: The power :func:`cells_needed` plans for.
POWER = 0.8

#: Every verdict :func:`verdict` can give.
VERDICTS = ("holds", "holds, below margin", "holds, better", "reversed", "reversed, below margin", "no effect", "inconclusive")

#: The rule of :func:`judge_family` and :func:`verdict`, one paragraph, printed in every report.
RULE = (
    "Each claim compares a treatment row with a baseline row on one metric, cell by cell (a cell is "
    "one scene and seed); the difference is oriented so that positive means 'as the paper says'. The "
    "interval is the 95 % t interval of the mean difference over cells (stratified by scene where "
    "there are several), 'the 90 % interval' its 90 % counterpart. Margins are absolute, declared in "
    "code with the claim before the confirmatory run. Each claim has one primary metric; the family "
    "of a preset's primary tests (claims x scenes) is adjusted by Holm's method, its secondary tests "
    "by Benjamini-Hochberg. A claim that the treatment improves (superiority) is tested by the exact "
    "sign-flip test of 'no difference': if its adjusted p <= 0.05 and the interval lies above 0 it "
    "holds ('holds, below margin' when the whole interval is below the margin: real, but too small "
    "to count); if adjusted p <= 0.05 and the interval lies below 0 it is reversed ('reversed, below "
    "margin' likewise); otherwise, if the two one-sided t tests against the margin reject after the "
    "same adjustment (unadjusted: the 90 % interval inside [-margin, margin]) there is no effect; "
    "otherwise it is inconclusive. A claim that the treatment is about as good (non-inferiority) is "
    "tested by the t test of 'the difference is -margin': if its adjusted p <= 0.05 and the mean lies "
    "above -margin it holds ('holds, better' when the interval also lies above 0, unadjusted); if "
    "the mean lies below -margin it is reversed; otherwise inconclusive. One cell gives no test and "
    "the verdict is inconclusive. Verdicts are confirmatory only on cells whose seeds are 1000 and up, "
    "which nothing else used; on other seeds they are exploratory."
)

_BETTER = ("lower", "higher")
_KINDS = ("superiority", "non-inferiority")


def _check_margin(margin: float) -> float:
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.floating, np.integer)):
        raise TypeError(f"margin must be a number, got {margin!r}")
    if not (math.isfinite(margin) and margin > 0):
        raise ValueError(f"margin must be finite and > 0 (the smallest difference that counts, in the metric's units), got {margin}")
    return float(margin)


@dataclass(frozen=True)
class Claim:
    """One claim of the paper that a study tests.

    ``metric`` is the column compared; ``treatment`` and ``baseline`` are row labels of the study;
    ``better`` is the paper's direction of a good value; ``margin`` (in the metric's units, > 0) is
    the smallest difference that counts; ``primary`` is False for a secondary metric of the claim.

    >>> Claim("three frames beat two", "DOC+ beats DOC", "rte_percent", "(h) DOC+", "(f) DOC", "lower", margin=0.05).kind
    'superiority'
    """

    name: str
    statement: str
    metric: str
    treatment: str
    baseline: str
    better: Literal["lower", "higher"]
    kind: Literal["superiority", "non-inferiority"] = "superiority"
    margin: float = 0.0
    primary: bool = True

    def __post_init__(self) -> None:
        for name in ("name", "statement", "metric", "treatment", "baseline"):
            v = getattr(self, name)
            if not isinstance(v, str) or not v.strip():
                raise ValueError(f"Claim.{name} must be a non-empty string, got {v!r}")
        if self.treatment == self.baseline:
            raise ValueError(f"claim {self.name!r} compares row {self.treatment!r} with itself")
        if self.better not in _BETTER:
            raise ValueError(f"Claim.better must be 'lower' or 'higher', got {self.better!r}")
        if self.kind not in _KINDS:
            raise ValueError(f"Claim.kind must be one of {', '.join(_KINDS)}; got {self.kind!r}")
        object.__setattr__(self, "margin", _check_margin(self.margin))
        if not isinstance(self.primary, bool):
            raise TypeError(f"Claim.primary must be True or False, got {self.primary!r}")

    def on(self, metric: str, margin: float, primary: bool = False) -> Claim:
        """The same claim on another ``metric`` with its own ``margin`` (secondary by default)."""
        return Claim(self.name, self.statement, metric, self.treatment, self.baseline, self.better, self.kind, margin, primary)


@dataclass(frozen=True)
class ClaimTest:
    """A claim with its evidence: the two rows' per-cell values (shape ``(cells,)``, the same cell
    order), each cell's stratum (its scene) and ``where`` the test applies (a scene, a noise level)."""

    claim: Claim
    treatment_values: Sequence[float] | np.ndarray
    baseline_values: Sequence[float] | np.ndarray
    strata: Sequence[str] | None = None
    where: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    def oriented(self) -> np.ndarray:
        """The per-cell differences, positive = the treatment is better in the paper's direction."""
        d = differences(self.treatment_values, self.baseline_values)
        return d if self.claim.better == "higher" else -d


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (Holm 1979), in the input order: the i-th smallest p is
    multiplied by ``m - i + 1`` (i from 1), made non-decreasing along that order and capped at 1.

    >>> holm([0.01, 0.04, 0.03]).round(4).tolist()
    [0.03, 0.06, 0.06]
    """
    p = np.asarray(p_values, dtype=np.float64)
    if p.size == 0:
        return p
    order = np.argsort(p, kind="stable")
    m = p.size
    stepped = np.maximum.accumulate(np.minimum(1.0, (m - np.arange(m)) * p[order]))
    out = np.empty(m)
    out[order] = stepped
    return out


def benjamini_hochberg(p_values: Sequence[float]) -> np.ndarray:
    """Benjamini-Hochberg adjusted p-values (``scipy.stats.false_discovery_control``)."""
    p = np.asarray(p_values, dtype=np.float64)
    return p if p.size == 0 else np.asarray(stats.false_discovery_control(p, method="bh"))


def tost_p_value(d: np.ndarray, margin: float, strata: Sequence[str] | None = None) -> float:
    """The p-value of the two one-sided t tests of "the mean difference lies outside [-margin,
    margin]" (the larger of the two one-sided p-values); 1.0 for one cell."""
    return max(t_test(d, -margin, strata, alternative="greater"), t_test(d, margin, strata, alternative="less"))


def cells_needed(sd: float, margin: float, alpha: float = ALPHA, power: float = POWER, limit: int = 100_000) -> int:
    """The fewest cells for which the two-sided t test at level ``alpha`` detects a true mean
    difference of one ``margin`` with probability ``power``, given the per-cell differences' standard
    deviation ``sd`` (from a pilot run); never fewer than the exact sign-flip test needs to reach
    ``alpha`` at all (``2^(1 - n) <= alpha``).  ``limit`` when even that many do not suffice.

    >>> cells_needed(sd=1.0, margin=1.0)
    10
    """
    if not (math.isfinite(sd) and sd >= 0):
        raise ValueError(f"sd must be finite and >= 0, got {sd}")
    margin = _check_margin(margin)
    floor = max(2, math.ceil(1 - math.log2(alpha)))
    if sd == 0:
        return floor
    effect = margin / sd
    # the t test needs at least the normal approximation's cells: start the scan there
    normal = math.ceil(((stats.norm.ppf(1 - alpha / 2) + stats.norm.ppf(power)) / effect) ** 2)
    for n in range(max(floor, min(normal, limit)), limit + 1):
        df = n - 1
        crit = float(stats.t.ppf(1 - alpha / 2, df))
        nc = effect * math.sqrt(n)
        if float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc)) >= power:
            return n
    return limit


def verdict(kind: str, margin: float, difference: Interval, p_adjusted: float, p_tost_adjusted: float = 1.0,
            alpha: float = ALPHA) -> str:
    """The verdict of :data:`RULE` from an oriented ``difference`` (95 % interval, positive = as the
    paper says), the claim's adjusted p-value and, for a superiority claim, the adjusted p-value of
    its two one-sided tests against the margin."""
    if kind not in _KINDS:
        raise ValueError(f"claim kind must be one of {', '.join(_KINDS)}; got {kind!r}")
    margin = _check_margin(margin)
    if not difference.has_interval:
        return "inconclusive"
    low, high, mean = difference.low, difference.high, difference.estimate
    significant = p_adjusted <= alpha
    if kind == "superiority":
        if significant and low > 0:
            return "holds, below margin" if high < margin else "holds"
        if significant and high < 0:
            return "reversed, below margin" if low > -margin else "reversed"
        return "no effect" if p_tost_adjusted <= alpha else "inconclusive"
    if significant and mean > -margin:
        return "holds, better" if low > 0 else "holds"
    if significant and mean < -margin:
        return "reversed"
    return "inconclusive"


def _evidence(test: ClaimTest, confidence: float) -> dict[str, Any]:
    c = test.claim
    d = test.oriented()
    strata = None if test.strata is None else list(as_strata(test.strata, d.size))
    interval = t_interval(d, strata, confidence)
    interval_90 = t_interval(d, strata, 0.90)
    if c.kind == "superiority":
        p, method = sign_flip_test(d), "exact sign-flip" if d.size <= EXACT_SIGN_FLIP_CELLS else "Monte Carlo sign-flip"
        p_tost = tost_p_value(d, c.margin, strata)
    else:
        p, method = t_test(d, -c.margin, strata), "t test against -margin"
        p_tost = math.nan
    sd = float(np.std(d, ddof=1)) if d.size > 1 else math.nan
    return {"d": d, "interval": interval, "interval_90": interval_90, "p": p, "test": method, "p_tost": p_tost, "sd": sd}


def judge_family(tests: Sequence[ClaimTest], confirmatory: bool, confidence: float = CONFIDENCE,
                 alpha: float = ALPHA) -> list[dict[str, Any]]:
    """The verdicts of one family of claim tests (a preset's claims x scenes), by :data:`RULE`.

    ``confirmatory`` says whether every judged cell lies in the confirmatory seed range
    (:func:`docvo.study.seeds.is_confirmatory`); it labels the verdicts, it does not change them.
    Returns one record per test, in order: the claim's fields, ``where``, ``role`` ("primary" /
    "secondary"), ``difference`` (the oriented 95 % interval's ``to_dict()``), ``interval_90``,
    ``p_value`` and ``test``, ``p_adjusted`` and ``adjustment`` ("holm" / "bh"), ``family_size``
    (the tests sharing that adjustment), ``sd`` of the per-cell differences, ``cells_needed`` for
    80 % power at the margin at the Bonferroni level of the family (a plan for the next run),
    ``confirmatory`` and ``verdict``.
    """
    evidence = [_evidence(t, confidence) for t in tests]
    primary = [i for i, t in enumerate(tests) if t.claim.primary]
    secondary = [i for i, t in enumerate(tests) if not t.claim.primary]
    adjusted = np.full(len(tests), math.nan)
    tost = np.full(len(tests), 1.0)
    for members, adjust in ((primary, holm), (secondary, benjamini_hochberg)):
        if not members:
            continue
        adjusted[members] = adjust([evidence[i]["p"] for i in members])
        sup = [i for i in members if tests[i].claim.kind == "superiority"]
        if sup:
            tost[sup] = adjust([evidence[i]["p_tost"] for i in sup])
    out = []
    for i, (t, e) in enumerate(zip(tests, evidence)):
        c = t.claim
        size = len(primary) if c.primary else len(secondary)
        level = alpha / size if c.primary else alpha
        out.append({
            "claim": c.name, "statement": c.statement, "metric": c.metric, "treatment": c.treatment, "baseline": c.baseline,
            "better": c.better, "kind": c.kind, "margin": c.margin, "where": t.where, "role": "primary" if c.primary else "secondary",
            "difference": e["interval"].to_dict(), "interval_90": e["interval_90"].to_dict(),
            "p_value": e["p"], "test": e["test"], "p_adjusted": float(adjusted[i]), "adjustment": "holm" if c.primary else "bh",
            "family_size": size, "sd": None if math.isnan(e["sd"]) else e["sd"],
            "cells_needed": None if math.isnan(e["sd"]) else cells_needed(e["sd"], c.margin, level),
            "confirmatory": bool(confirmatory),
            "verdict": verdict(c.kind, c.margin, e["interval"], float(adjusted[i]), float(tost[i]), alpha),
            **dict(t.extra),
        })
    return out


def claim_tests(claims: Sequence[Claim], values: Mapping[str, Sequence[float]], strata: Sequence[str] | None = None,
                where: str = "") -> list[ClaimTest]:
    """``claims`` on ``values`` (row label -> per-cell values in one cell order, as
    :func:`docvo.study.report.cell_values` gives them); a missing row is a ValueError naming it."""
    out = []
    for c in claims:
        for row in (c.treatment, c.baseline):
            if row not in values:
                present = ", ".join(repr(r) for r in values) or "none"
                raise ValueError(f"claim {c.name!r} needs row {row!r}; rows present: {present}")
        out.append(ClaimTest(c, values[c.treatment], values[c.baseline], strata, where))
    return out
