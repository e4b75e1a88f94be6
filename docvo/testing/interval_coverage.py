"""Coverage and false-verdict simulation of interval rules over cells: vectorised forms of
:mod:`docvo.study.intervals` for thousands of simulated studies at once, and the rule docvo used
before (the BCa bootstrap, "holds iff low > 0") as the reference known to fail those checks.

Check your own interval or verdict rule the way ``tests/study/test_intervals.py`` checks docvo's:
draw per-cell differences with a known mean (:func:`draw`), compute the rule on every row, count how
often it covers the mean or calls a direction when there is none.  Each vectorised function here is
checked against the core's own function before a simulation relies on it.

- :func:`draw`, :func:`t_bounds`, :func:`stratified_t_bounds`, :func:`sign_flip_p`,
  :func:`holm_rows`, :func:`directional`: the current rule, vectorised;
- :func:`bootstrap_interval`, :func:`old_verdict`: the old rule (a faithful copy of
  ``docvo.study.intervals.bootstrap_interval`` at commit 0cf4f9b, input checks dropped), kept so that
  a check can be shown to fail: it covers 88.8 % at 8 normal cells and calls a direction 12 % of
  the time with no effect.
"""


import itertools
import math

import numpy as np
from scipy import stats
from scipy.special import ndtr, ndtri


def draw(rng: np.random.Generator, dist: str, size: tuple[int, ...], scale: float = 1.0) -> np.ndarray:
    """Per-cell differences with true mean 0: ``"normal"`` or ``"t3"`` (Student's t with 3 degrees of
    freedom, heavy tails, finite variance), times ``scale``."""
    if dist == "normal":
        return scale * rng.standard_normal(size)
    if dist == "t3":
        return scale * rng.standard_t(3, size)
    raise ValueError(f"unknown distribution {dist!r}")


def t_bounds(x: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of the unstratified t interval of each row of ``x`` (shape ``(S, n)``)."""
    n = x.shape[1]
    mean = x.mean(1)
    half = stats.t.ppf(0.5 + 0.5 * confidence, n - 1) * x.std(1, ddof=1) / np.sqrt(n)
    return mean - half, mean + half


def stratified_t_bounds(x: np.ndarray, strata: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of the stratified t interval of each row of ``x`` (shape ``(S, n)``), cells
    labelled by ``strata`` (shape ``(n,)``): variance ``sum_s (n_s/n)^2 var_s / n_s``,
    Welch-Satterthwaite degrees of freedom ``var^2 / sum_s (part_s^2 / (n_s - 1))``."""
    n = x.shape[1]
    parts, dfs = [], []
    for lab in dict.fromkeys(strata.tolist()):
        sel = strata == lab
        k = int(sel.sum())
        parts.append((k / n) ** 2 * x[:, sel].var(1, ddof=1) / k)
        dfs.append(k - 1)
    parts = np.stack(parts)
    var = parts.sum(0)
    df = var**2 / np.sum(parts**2 / np.array(dfs)[:, None], axis=0)
    half = stats.t.ppf(0.5 + 0.5 * confidence, df) * np.sqrt(var)
    mean = x.mean(1)
    return mean - half, mean + half


def sign_flip_p(x: np.ndarray, alternative: str = "two-sided", chunk: int = 250) -> np.ndarray:
    """The exact sign-flip p-value of each row of ``x`` (shape ``(S, n)``, n <= 16), by enumerating
    all ``2^n`` sign patterns of the sum, with scipy.stats.permutation_test's tolerance (a null
    statistic within ``100 eps |observed|`` of the observed one counts as equal)."""
    s, n = x.shape
    patterns = np.array(list(itertools.product((-1.0, 1.0), repeat=n)))  # (2^n, n)
    out = np.empty(s)
    for a in range(0, s, chunk):
        xs = x[a : a + chunk]
        null = patterns @ xs.T  # (2^n, chunk)
        obs = xs.sum(1)
        gamma = np.abs(100 * np.finfo(np.float64).eps * obs)
        greater = np.count_nonzero(null >= obs - gamma, axis=0) / patterns.shape[0]
        less = np.count_nonzero(null <= obs + gamma, axis=0) / patterns.shape[0]
        p = {"greater": greater, "less": less, "two-sided": np.minimum(1.0, 2 * np.minimum(greater, less))}[alternative]
        out[a : a + chunk] = np.where(np.any(xs != 0, axis=1), p, 1.0)
    return out


def holm_rows(p: np.ndarray) -> np.ndarray:
    """Holm's adjusted p-values of each row of ``p`` (shape ``(S, m)``): the i-th smallest times
    ``m - i + 1``, running maximum along the sorted order, capped at 1, back in the input order."""
    s, m = p.shape
    order = np.argsort(p, axis=1, kind="stable")
    stepped = np.maximum.accumulate(np.minimum(1.0, (m - np.arange(m)) * np.take_along_axis(p, order, 1)), axis=1)
    out = np.empty_like(p)
    np.put_along_axis(out, order, stepped, 1)
    return out


def directional(x: np.ndarray, family: int = 1, alpha: float = 0.05) -> np.ndarray:
    """Whether each simulated superiority claim reads "holds" or "reversed" (any "below margin"
    variant included) by the rule of docvo.study.verdicts: ``x`` has shape ``(S * family, n)``, one
    row a claim's oriented per-cell differences, ``family`` consecutive rows one family (Holm over
    it); directional iff the Holm-adjusted exact sign-flip p is at most ``alpha`` and the 95 % t
    interval excludes 0.  Returns shape ``(S, family)``.  The sign-flip test runs only in families
    with a claim whose t interval excludes 0 (elsewhere no claim can be directional)."""
    low, high = t_bounds(x)
    excludes = ((low > 0) | (high < 0)).reshape(-1, family)
    relevant = np.repeat(excludes.any(1), family)
    p = np.ones(x.shape[0])
    p[relevant] = sign_flip_p(x[relevant])
    return excludes & (holm_rows(p.reshape(-1, family)) <= alpha)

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
