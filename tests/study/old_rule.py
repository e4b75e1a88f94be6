"""The rule the statistics core replaced (issue 32), kept as the reference that is known to fail the
coverage and false-verdict checks of ``test_intervals.py`` and ``test_verdicts.py``: a check that
the old rule passes would show nothing.

- :func:`bootstrap_interval`: the BCa bootstrap interval of the mean, a faithful copy of
  ``docvo.study.intervals.bootstrap_interval`` at commit 0cf4f9b (its NaN/equal-value branches
  and the block-wise draws included; input checks dropped, the callers here pass clean arrays).
- :func:`old_verdict`: the old ``verdict`` for an "improves" claim: holds iff the interval's low
  bound is above 0, reversed iff its high bound is below 0 (no margin, no multiplicity control).
"""

import math

import numpy as np
from scipy.special import ndtr, ndtri

_BLOCK_ELEMENTS = 1 << 20


def bootstrap_interval(x: np.ndarray, confidence: float = 0.95, resamples: int = 9999, seed: int = 0) -> tuple[float, float]:
    """``(low, high)`` of the BCa bootstrap interval of the mean of ``x`` (shape ``(n,)``), NaN for
    one value; the draws are ``default_rng(seed).integers(0, n, (resamples, n))`` in blocks."""
    x = np.asarray(x, dtype=np.float64)
    n, mean, B = x.size, float(np.mean(x)), resamples
    if n == 1:
        return math.nan, math.nan
    if np.all(x == x[0]):
        return mean, mean
    rng = np.random.default_rng(seed)
    block = max(1, _BLOCK_ELEMENTS // n)
    theta_b = np.concatenate([np.mean(x[rng.integers(0, n, (min(block, B - s), n))], axis=-1) for s in range(0, B, block)])
    share = (np.count_nonzero(theta_b < mean) + np.count_nonzero(theta_b <= mean)) / (2 * B)
    z0 = float(ndtri(min(max(share, 0.5 / B), 1 - 0.5 / B)))
    jack = (x.sum() - x) / (n - 1)
    d = jack.mean() - jack
    a = float(np.sum(d**3) / (6.0 * np.sum(d**2) ** 1.5))
    z_lo = float(ndtri((1 - confidence) / 2))
    levels = [float(ndtr(z0 + (z0 + z) / (1 - a * (z0 + z)))) for z in (z_lo, -z_lo)]
    low, high = np.quantile(theta_b, levels)
    return float(low), float(high)


def old_verdict(low: float, high: float) -> str:
    """The old verdict of an "improves" claim on an oriented interval (its directional branches)."""
    if math.isnan(low):
        return "inconclusive"
    if low > 0:
        return "holds"
    if high < 0:
        return "reversed"
    return "not directional"
