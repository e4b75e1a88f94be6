"""Confidence intervals and tests over cells, the unit of replication of a study.

A study's cell is one (scene, seed): every trial of a cell shares one rendered scene, so trials are
not independent and every interval here is over per-cell values (a cell's mean error, its success
rate), never over trials pooled across cells.

- :func:`t_interval`: the mean of per-cell values with Student's t interval; with ``strata`` (the
  scene of each cell) the stratified mean, its variance summed over strata and Welch-Satterthwaite
  degrees of freedom, so that a difference between scenes does not count as noise.
- :func:`paired_difference`: :func:`t_interval` of ``treatment - baseline`` paired by cell, which
  removes the between-cell spread that two separate intervals carry.
- :func:`sign_flip_test`: the p-value of "the per-cell differences are symmetric about 0" by the
  exact sign-flip permutation test (every one of the ``2^n`` sign patterns up to
  :data:`EXACT_SIGN_FLIP_CELLS` cells, counted by meeting in the middle; a seeded Monte Carlo by
  ``scipy.stats.permutation_test`` beyond); exact zeros (tied cells) are handled as what they are,
  differences whose sign cannot flip.
- :func:`t_test`: the two-sided p-value of "the mean difference equals ``null``" by the t statistic
  of :func:`t_interval` (the test behind a shifted null such as a non-inferiority margin, where a
  sign flip has no exchangeability to rest on).

Coverage was measured by simulation (``tests/study/test_intervals.py``): the nominal 95 % t
interval covers the true mean at 8 and 16 cells on normal and t(3) differences at least 94 % of the
time, where the BCa bootstrap this replaced covered 85-93 %.

Every interval is an :class:`Interval`; ``low`` and ``high`` are NaN when no interval exists (one
cell).  No file I/O here; :meth:`Interval.to_dict` gives strict JSON.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: The confidence level of every interval a study prints.
CONFIDENCE = 0.95

#: Up to this many cells the sign-flip test counts every sign pattern exactly (2^32, as two halves
#: of 2^16 sums each: milliseconds).
EXACT_SIGN_FLIP_CELLS = 32

#: Sign patterns drawn by the Monte Carlo sign-flip test beyond :data:`EXACT_SIGN_FLIP_CELLS` cells.
SIGN_FLIP_RESAMPLES = 99_999

@dataclass(frozen=True)
class Interval:
    """A point estimate with its two-sided confidence interval.

    ``n`` is the number of cells behind it; ``method`` names how the interval was made ("t",
    "stratified t"). ``low`` and ``high`` are both NaN
    when no interval exists, otherwise ``low <= high``.
    """

    estimate: float
    low: float
    high: float
    n: int
    method: str
    confidence: float = CONFIDENCE

    def __post_init__(self) -> None:
        for name in ("estimate", "low", "high", "confidence"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise TypeError(f"Interval.{name} must be a number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if not math.isfinite(self.estimate):
            raise ValueError(f"Interval.estimate must be finite, got {self.estimate}")
        if math.isnan(self.low) != math.isnan(self.high):
            raise ValueError(f"Interval bounds must both be NaN or both be numbers, got [{self.low}, {self.high}]")
        if self.has_interval and not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"Interval bounds must be finite with low <= high, got [{self.low}, {self.high}]")
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 0:
            raise ValueError(f"Interval.n must be a non-negative integer, got {self.n!r}")
        object.__setattr__(self, "n", int(self.n))
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"Interval.confidence must lie in (0, 1), got {self.confidence}")
        if not isinstance(self.method, str) or not self.method:
            raise ValueError(f"Interval.method must be a non-empty string, got {self.method!r}")

    @property
    def has_interval(self) -> bool:
        """False when the bounds are NaN (too few observations for an interval)."""
        return not math.isnan(self.low)

    def excludes(self, x: float) -> bool:
        """True when ``x`` lies outside ``[low, high]``; False when there is no interval."""
        return self.has_interval and (x < self.low or x > self.high)

    def within(self, lo: float, hi: float) -> bool:
        """True when ``[low, high]`` lies inside ``[lo, hi]``; False when there is no interval."""
        return self.has_interval and lo <= self.low and self.high <= hi

    def format(self, spec: str = ".3g", scale: float = 1.0, unit: str = "") -> str:
        """``"34.0 % [28.1, 40.3]"`` for ``format(".1f", 100, " %")``; values are multiplied by
        ``scale`` and written with the format ``spec``; ``"3.2 m (n=1, no interval)"`` without bounds."""
        est = f"{self.estimate * scale:{spec}}{unit}"
        if not self.has_interval:
            return f"{est} (n={self.n}, no interval)"
        return f"{est} [{self.low * scale:{spec}}, {self.high * scale:{spec}}]"

    def to_dict(self) -> dict:
        """``{"estimate", "low", "high", "n", "confidence", "method"}``, ``None`` for NaN bounds
        (strict JSON has no NaN)."""
        return {
            "estimate": self.estimate,
            "low": self.low if self.has_interval else None,
            "high": self.high if self.has_interval else None,
            "n": self.n,
            "confidence": self.confidence,
            "method": self.method,
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> Interval:
        """The inverse of :meth:`to_dict`; a missing key is a ValueError naming it."""
        keys = ("estimate", "low", "high", "n", "confidence", "method")
        missing = [k for k in keys if k not in d]
        if missing:
            raise ValueError(f"an interval needs the keys {', '.join(keys)}; missing: {', '.join(missing)}")
        bound = {k: math.nan if d[k] is None else d[k] for k in ("low", "high")}
        return cls(estimate=d["estimate"], n=d["n"], confidence=d["confidence"], method=d["method"], **bound)


def _check_confidence(confidence: float) -> float:
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float, np.floating)):
        raise TypeError(f"confidence must be a number in (0, 1), got {confidence!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    return float(confidence)


def _check_count(name: str, v: object) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {v!r}")
    return int(v)


def as_values(values: Sequence[float] | np.ndarray, name: str = "values") -> np.ndarray:
    """``values`` as a float64 array of shape ``(n,)``, ``n >= 1``, all finite; a ValueError naming
    ``name`` and the problem otherwise."""
    try:
        x = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numbers: {exc}") from None
    if x.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {x.shape}")
    if x.size == 0:
        raise ValueError(f"{name} is empty")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise ValueError(f"{name} must be finite; index {int(bad[0])} is {x[bad[0]]}")
    return x


def as_strata(strata: Sequence[str] | None, n: int) -> np.ndarray | None:
    """``strata`` (one label per cell) as an array of shape ``(n,)``, or None; a ValueError naming
    the problem otherwise."""
    if strata is None:
        return None
    labels = np.asarray(list(strata), dtype=object)
    if labels.shape != (n,):
        raise ValueError(f"strata must give one label per cell: {n} cells, {labels.size} labels")
    return labels


def _spread(x: np.ndarray, strata: np.ndarray | None) -> tuple[float, float, str]:
    """``(standard error of the mean, degrees of freedom, method)`` of ``x`` (n >= 2).

    Stratified (every stratum with at least two cells, at least two strata): the variance of the
    mean is ``sum_s (n_s / n)^2 var_s / n_s`` with Welch-Satterthwaite degrees of freedom; the mean
    itself, with weights ``n_s / n``, is the plain mean.  Otherwise the plain ``s / sqrt(n)``,
    ``n - 1``."""
    n = x.size
    if strata is not None:
        labels = list(dict.fromkeys(strata.tolist()))
        sizes = [int(np.count_nonzero(strata == lab)) for lab in labels]
        if len(labels) > 1 and min(sizes) >= 2:
            parts = np.array([(k / n) ** 2 * np.var(x[strata == lab], ddof=1) / k for lab, k in zip(labels, sizes)])
            var = float(parts.sum())
            if var == 0.0:
                return 0.0, float(n - len(labels)), "stratified t"
            df = var**2 / float(np.sum(parts**2 / (np.array(sizes) - 1)))
            return math.sqrt(var), df, "stratified t"
    return float(np.std(x, ddof=1)) / math.sqrt(n), float(n - 1), "t"


def t_interval(
    values: Sequence[float] | np.ndarray,
    strata: Sequence[str] | None = None,
    confidence: float = CONFIDENCE,
) -> Interval:
    """The mean of per-cell ``values`` (shape ``(n,)``) with its two-sided t interval.

    ``strata`` (one label per cell, e.g. its scene) makes it the stratified interval of
    :func:`_spread`; a stratum with a single cell falls back to the unstratified interval (its
    variance cannot be estimated).  One cell has no interval (NaN bounds); equal values give
    ``low == high == the value``.

    >>> t_interval([1.0, 2.0, 3.0]).format(".3g")
    '2 [-0.484, 4.48]'
    """
    x = as_values(values)
    c = _check_confidence(confidence)
    groups = as_strata(strata, x.size)
    mean = float(np.mean(x))
    if x.size == 1:
        return Interval(estimate=mean, low=math.nan, high=math.nan, n=1, method="t", confidence=c)
    se, df, method = _spread(x, groups)
    half = float(stats.t.ppf(0.5 + 0.5 * c, df)) * se if se > 0 else 0.0
    return Interval(estimate=mean, low=mean - half, high=mean + half, n=x.size, method=method, confidence=c)


def paired_difference(
    treatment: Sequence[float] | np.ndarray,
    baseline: Sequence[float] | np.ndarray,
    strata: Sequence[str] | None = None,
    confidence: float = CONFIDENCE,
) -> Interval:
    """The mean of ``treatment - baseline`` (both shape ``(n,)``, paired by index, i.e. by cell)
    with the t interval of :func:`t_interval` over the ``n`` differences."""
    return t_interval(differences(treatment, baseline), strata=strata, confidence=confidence)


def differences(treatment: Sequence[float] | np.ndarray, baseline: Sequence[float] | np.ndarray) -> np.ndarray:
    """``treatment - baseline`` (both shape ``(n,)``, paired by index); a ValueError naming both
    lengths when they differ."""
    t, b = as_values(treatment, "treatment"), as_values(baseline, "baseline")
    if t.size != b.size:
        raise ValueError(f"paired values need equal lengths: treatment has {t.size}, baseline has {b.size}")
    return t - b


def t_test(
    values: Sequence[float] | np.ndarray,
    null: float = 0.0,
    strata: Sequence[str] | None = None,
    alternative: str = "two-sided",
) -> float:
    """The p-value of "the mean of ``values`` is ``null``" against ``alternative`` ("two-sided",
    "greater": above ``null``, "less") by the t statistic with the spread and degrees of freedom of
    :func:`t_interval`; 1.0 for one cell; for equal values (no spread) 0.0 or 1.0 by which side of
    ``null`` they lie (1.0 on it)."""
    x = as_values(values)
    if alternative not in ("two-sided", "greater", "less"):
        raise ValueError(f"alternative must be 'two-sided', 'greater' or 'less', got {alternative!r}")
    if x.size == 1:
        return 1.0
    se, df, _ = _spread(x, as_strata(strata, x.size))
    delta = float(np.mean(x)) - float(null)
    if se == 0.0:
        side = {"two-sided": delta != 0.0, "greater": delta > 0.0, "less": delta < 0.0}[alternative]
        return 0.0 if side else 1.0
    t = delta / se
    if alternative == "greater":
        return float(stats.t.sf(t, df))
    if alternative == "less":
        return float(stats.t.cdf(t, df))
    return float(min(1.0, 2.0 * stats.t.sf(abs(t), df)))


def _sum_statistic(x: np.ndarray, axis: int = -1) -> np.ndarray:
    # the sum ranks sign patterns exactly as the mean does, without a division per pattern
    return np.sum(x, axis=axis)


def _signed_sums(x: np.ndarray) -> np.ndarray:
    """``sum_i e_i x_i`` for every sign pattern ``e`` of ``x`` (``2^len(x)`` values)."""
    sums = np.zeros(1)
    for v in x:
        sums = np.concatenate([sums + v, sums - v])
    return sums


def _exact_sign_flip(x: np.ndarray) -> tuple[float, float]:
    """``(P(S >= s), P(S <= s))`` over all ``2^n`` sign patterns, ``S`` the signed sum and ``s`` the
    observed one, with scipy's relative tolerance for ties (``100 eps |s|``): the patterns of the
    first half's sums against the sorted second half's, by binary search."""
    half = x.size // 2
    first, second = _signed_sums(x[:half]), np.sort(_signed_sums(x[half:]))
    observed = float(np.sum(x))
    tol = abs(100 * np.finfo(np.float64).eps * observed)
    at_least = second.size * first.size - np.searchsorted(second, observed - tol - first, side="left").sum()
    at_most = np.searchsorted(second, observed + tol - first, side="right").sum()
    total = float(first.size * second.size)
    return float(at_least) / total, float(at_most) / total


def sign_flip_test(values: Sequence[float] | np.ndarray, alternative: str = "two-sided", seed: int = 0) -> float:
    """The p-value of "each per-cell difference is as likely positive as negative" (symmetric
    about 0) against ``alternative`` ("two-sided", "greater": the mean is above 0, "less").

    The null distribution of the sum is every ``2^n`` sign pattern up to
    :data:`EXACT_SIGN_FLIP_CELLS` cells (exact, as ``scipy.stats.permutation_test(...,
    n_resamples=np.inf)`` gives it, ties within its tolerance), otherwise
    :data:`SIGN_FLIP_RESAMPLES` patterns drawn with ``seed`` by ``scipy.stats.permutation_test``
    (p-values counting the observed pattern, never 0).  Two-sided: twice the smaller one-sided
    p-value, at most 1.  Zero differences (tied cells) flip to themselves.  With one cell,
    or every difference 0, the p-value is 1.

    >>> round(sign_flip_test([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]), 6)  # 2 of 64 patterns are as extreme
    0.03125
    """
    x = as_values(values)
    if alternative not in ("two-sided", "greater", "less"):
        raise ValueError(f"alternative must be 'two-sided', 'greater' or 'less', got {alternative!r}")
    if x.size < 2 or not np.any(x):
        return 1.0
    if x.size <= EXACT_SIGN_FLIP_CELLS:
        greater, less = _exact_sign_flip(x)
        return {"greater": greater, "less": less, "two-sided": min(1.0, 2.0 * min(greater, less))}[alternative]
    result = stats.permutation_test(
        (x,), _sum_statistic, permutation_type="samples", vectorized=True, alternative=alternative,
        n_resamples=SIGN_FLIP_RESAMPLES, rng=np.random.default_rng(seed),
    )
    return float(min(1.0, result.pvalue))
