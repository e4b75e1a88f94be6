"""Verdicts on the paper's claims, by a stated rule on a paired interval, not by eye.

A :class:`Claim` says that one row of a study (``treatment``) is better than another
(``baseline``) on a metric, in the paper's direction (``better``: lower or higher values), or that
the two are about as good (``kind="equivalent"``, within ``margin``). The evidence is the paired
difference by seed, oriented so that positive means "the treatment is better"
(:func:`oriented_difference`), and the verdict follows from its interval ``[low, high]``:

- ``improves`` claims: ``low > 0`` -> "holds"; ``high < 0`` -> "reversed"; ``-margin <= low`` and
  ``high <= margin`` -> "no effect"; otherwise "inconclusive".
- ``equivalent`` claims (``margin > 0``): ``[low, high]`` inside ``[-margin, margin]`` -> "holds";
  entirely outside it (``low > margin`` or ``high < -margin``) -> "reversed"; otherwise
  "inconclusive".
- no interval (fewer than two paired values) -> "inconclusive".

:data:`RULE` states this in one paragraph for reports to print.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from docvo.study.intervals import CONFIDENCE, Interval, as_values, paired_difference

#: Every verdict :func:`verdict` can give.
VERDICTS = ("holds", "reversed", "no effect", "inconclusive")

#: The rule of :func:`verdict`, one paragraph, for reports.
RULE = (
    "Each claim compares a treatment row with a baseline row on one metric. The evidence is the mean "
    "paired difference over seeds (and scenes), oriented so that a positive value means the treatment "
    "is better in the paper's direction, with its 95 % BCa bootstrap interval [low, high]. For a claim "
    "that the treatment improves on the baseline: low > 0 -> holds; high < 0 -> reversed; the interval "
    "inside [-margin, margin] -> no effect; otherwise inconclusive. For a claim that the two are "
    "equivalent (margin > 0): the interval inside [-margin, margin] -> holds; the interval entirely "
    "outside it (low > margin or high < -margin) -> reversed; otherwise inconclusive. With fewer than "
    "two paired values there is no interval and the verdict is inconclusive."
)

_BETTER = ("lower", "higher")
_KINDS = ("improves", "equivalent")


def _check_rule(kind: str, margin: float) -> float:
    if kind not in _KINDS:
        raise ValueError(f"claim kind must be one of {', '.join(_KINDS)}; got {kind!r}")
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.floating, np.integer)):
        raise TypeError(f"margin must be a number, got {margin!r}")
    if not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be finite and >= 0, got {margin}")
    if kind == "equivalent" and margin <= 0:
        raise ValueError("an 'equivalent' claim needs margin > 0 (the difference that counts as 'about as good')")
    return float(margin)


@dataclass(frozen=True)
class Claim:
    """One claim of the paper that a study tests.

    ``metric`` is the column compared; ``treatment`` and ``baseline`` are row labels of the study;
    ``better`` is the paper's direction of a good value; ``margin`` (in the metric's units) is the
    difference too small to matter.
    """

    name: str
    statement: str
    metric: str
    treatment: str
    baseline: str
    better: Literal["lower", "higher"]
    kind: Literal["improves", "equivalent"] = "improves"
    margin: float = 0.0

    def __post_init__(self) -> None:
        for field in ("name", "statement", "metric", "treatment", "baseline"):
            v = getattr(self, field)
            if not isinstance(v, str) or not v.strip():
                raise ValueError(f"Claim.{field} must be a non-empty string, got {v!r}")
        if self.treatment == self.baseline:
            raise ValueError(f"claim {self.name!r} compares row {self.treatment!r} with itself")
        if self.better not in _BETTER:
            raise ValueError(f"Claim.better must be 'lower' or 'higher', got {self.better!r}")
        object.__setattr__(self, "margin", _check_rule(self.kind, self.margin))


def oriented_difference(
    claim: Claim,
    treatment_values: Sequence[float] | np.ndarray,
    baseline_values: Sequence[float] | np.ndarray,
    confidence: float = CONFIDENCE,
    resamples: int = 9999,
    seed: int = 0,
) -> Interval:
    """The paired difference (values of shape ``(n,)``, paired by index) oriented so that positive
    means the treatment is better: ``baseline - treatment`` when lower is better, ``treatment -
    baseline`` when higher is."""
    t, b = as_values(treatment_values, "treatment"), as_values(baseline_values, "baseline")
    if t.size != b.size:
        raise ValueError(f"paired values need equal lengths: treatment has {t.size}, baseline has {b.size}")
    first, second = (t, b) if claim.better == "higher" else (b, t)
    return paired_difference(first, second, confidence=confidence, resamples=resamples, seed=seed)


def verdict(difference: Interval, kind: str, margin: float) -> str:
    """The verdict of :data:`RULE` for an oriented ``difference`` (positive = treatment better)."""
    margin = _check_rule(kind, margin)
    if not difference.has_interval:
        return "inconclusive"
    low, high = difference.low, difference.high
    if kind == "improves":
        if low > 0:
            return "holds"
        if high < 0:
            return "reversed"
        if -margin <= low and high <= margin:
            return "no effect"
        return "inconclusive"
    if -margin <= low and high <= margin:
        return "holds"
    if low > margin or high < -margin:
        return "reversed"
    return "inconclusive"


def judge(
    claim: Claim,
    values: Mapping[str, Sequence[float]],
    confidence: float = CONFIDENCE,
    resamples: int = 9999,
    seed: int = 0,
) -> dict:
    """The verdict on ``claim`` from ``values``: row label -> per-cell values (shape ``(cells,)``, the
    same cell order, e.g. by seed, for every row).

    Returns ``{"claim", "statement", "metric", "treatment", "baseline", "better", "kind", "margin",
    "difference", "verdict"}``, ``difference`` being the oriented interval's ``to_dict()``.
    """
    for row in (claim.treatment, claim.baseline):
        if row not in values:
            present = ", ".join(repr(r) for r in values) or "none"
            raise ValueError(f"claim {claim.name!r} needs row {row!r}; rows present: {present}")
    diff = oriented_difference(
        claim, values[claim.treatment], values[claim.baseline], confidence=confidence, resamples=resamples, seed=seed
    )
    return {
        "claim": claim.name,
        "statement": claim.statement,
        "metric": claim.metric,
        "treatment": claim.treatment,
        "baseline": claim.baseline,
        "better": claim.better,
        "kind": claim.kind,
        "margin": claim.margin,
        "difference": diff.to_dict(),
        "verdict": verdict(diff, claim.kind, claim.margin),
    }
