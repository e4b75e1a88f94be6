"""Confidence intervals for the figures a study prints: success rates, means over seeds, and paired
differences between rows.

- :func:`wilson_interval`: a success rate ``k / n`` with the Wilson score interval (equal to
  ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``).
- :func:`bootstrap_interval`: the mean of per-seed values (RTE, RRE, ATE, ...) with a BCa bootstrap
  interval (Efron & Tibshirani 1993, 14.3: bias correction from the bootstrap distribution,
  acceleration from the jackknife), as ``scipy.stats.bootstrap(method="BCa")`` computes it.
- :func:`paired_difference`: the bootstrap interval of the mean of ``treatment - baseline`` paired
  by index (by seed), which removes the between-seed spread that two separate intervals carry.

Every interval is an :class:`Interval`; ``low`` and ``high`` are NaN when no interval exists (a
bootstrap of fewer than two values).  No file I/O here; :meth:`Interval.to_dict` gives strict JSON.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr, ndtri

#: The confidence level of every interval a study prints.
CONFIDENCE = 0.95

#: Bootstrap resamples are drawn in blocks of at most this many indices (memory, not results:
#: the random stream and hence the interval do not depend on the block size).
_BLOCK_ELEMENTS = 1 << 20


@dataclass(frozen=True)
class Interval:
    """A point estimate with its two-sided confidence interval.

    ``n`` is the number of observations behind it (trials for a rate, seeds for a mean); ``method``
    names how the interval was made ("wilson", "bca bootstrap"). ``low`` and ``high`` are both NaN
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


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> Interval:
    """The success rate ``successes / trials`` with its Wilson score interval.

    The formula and its exact 0 / 1 ends at ``k = 0`` / ``k = n`` are scipy's (Newcombe 1998), so
    that the bounds equal ``binomtest(k, n).proportion_ci(confidence, method="wilson")``.
    """
    k, n = _check_count("successes", successes), _check_count("trials", trials)
    c = _check_confidence(confidence)
    if n < 1:
        raise ValueError(f"trials must be at least 1, got {n}")
    if not 0 <= k <= n:
        raise ValueError(f"successes must lie in [0, trials] = [0, {n}], got {k}")
    p = k / n
    z = float(ndtri(0.5 + 0.5 * c))
    denom = 2 * (n + z**2)
    center = (2 * n * p + z**2) / denom
    delta = z / denom * math.sqrt(4 * n * p * (1 - p) + z**2)
    low = 0.0 if k == 0 else center - delta
    high = 1.0 if k == n else center + delta
    return Interval(estimate=p, low=low, high=high, n=n, method="wilson", confidence=c)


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


def bootstrap_interval(
    values: Sequence[float] | np.ndarray,
    confidence: float = CONFIDENCE,
    resamples: int = 9999,
    seed: int = 0,
) -> Interval:
    """The mean of ``values`` (shape ``(n,)``) with a BCa bootstrap interval.

    ``resamples`` bootstrap samples are drawn by ``np.random.default_rng(seed).integers(0, n,
    (resamples, n))`` (the same stream as ``scipy.stats.bootstrap`` with that generator), so a seed
    gives the same interval every time. ``n == 1`` has no interval (NaN bounds); equal values give
    ``low == high == the value``. Where the mean lies outside every bootstrap mean (only possible
    with very few resamples) the bias correction is clipped to the nearest attainable percentile
    ``1 / (2 resamples)`` instead of becoming infinite.
    """
    x = as_values(values)
    c = _check_confidence(confidence)
    B, seed = _check_count("resamples", resamples), _check_count("seed", seed)
    if B < 1:
        raise ValueError(f"resamples must be at least 1, got {B}")
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    n, mean = x.size, float(np.mean(x))
    if n == 1:
        return Interval(estimate=mean, low=math.nan, high=math.nan, n=1, method="bca bootstrap", confidence=c)
    if np.all(x == x[0]):
        # every resample mean is the value: the interval is that point (the BCa formulas are 0/0)
        return Interval(estimate=mean, low=mean, high=mean, n=n, method="bca bootstrap", confidence=c)

    rng = np.random.default_rng(seed)
    block = max(1, _BLOCK_ELEMENTS // n)
    theta_b = np.concatenate(
        [np.mean(x[rng.integers(0, n, (min(block, B - s), n))], axis=-1) for s in range(0, B, block)]
    )

    # bias correction: where the sample mean falls in the bootstrap distribution (mid-rank)
    share = (np.count_nonzero(theta_b < mean) + np.count_nonzero(theta_b <= mean)) / (2 * B)
    z0 = float(ndtri(min(max(share, 0.5 / B), 1 - 0.5 / B)))
    # acceleration: skewness of the jackknife means (leave-one-out)
    jack = (x.sum() - x) / (n - 1)
    d = jack.mean() - jack
    a = float(np.sum(d**3) / (6.0 * np.sum(d**2) ** 1.5))

    z_lo = float(ndtri((1 - c) / 2))
    levels = [float(ndtr(z0 + (z0 + z) / (1 - a * (z0 + z)))) for z in (z_lo, -z_lo)]
    low, high = np.quantile(theta_b, levels)
    return Interval(estimate=mean, low=float(low), high=float(high), n=n, method="bca bootstrap", confidence=c)


def paired_difference(
    treatment: Sequence[float] | np.ndarray,
    baseline: Sequence[float] | np.ndarray,
    confidence: float = CONFIDENCE,
    resamples: int = 9999,
    seed: int = 0,
) -> Interval:
    """The mean of ``treatment - baseline`` (both shape ``(n,)``, paired by index, i.e. by seed)
    with the BCa bootstrap interval of :func:`bootstrap_interval` over the ``n`` differences."""
    t, b = as_values(treatment, "treatment"), as_values(baseline, "baseline")
    if t.size != b.size:
        raise ValueError(f"paired values need equal lengths: treatment has {t.size}, baseline has {b.size}")
    return bootstrap_interval(t - b, confidence=confidence, resamples=resamples, seed=seed)
