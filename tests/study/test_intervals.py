"""Intervals and tests of docvo.study.intervals: the t interval equals scipy's, the stratified one
the Welch-Satterthwaite formula, the sign-flip test a brute-force enumeration of every sign pattern,
the t test scipy's; by simulation the nominal 95 % interval covers the true mean at 8 and 16 cells
(where the old BCa bootstrap, kept in ``docvo.testing.interval_coverage``, does not); the Interval record round-trips
through strict JSON.

Measured coverage of the nominal 95 % interval (4000 seeded simulations per setting; the binomial sd
of a rate near 95 % is 0.34 %), true mean 0:

============================  ==========  ==========  ==========  ==========
interval                      8 normal    8 t(3)      16 normal   16 t(3)
============================  ==========  ==========  ==========  ==========
t                             95.1 %      96.2 %      95.5 %      95.1 %
stratified t (2 strata, sd 1  94.5 %      97.0 %      95.4 %      95.7 %
and 3)
old BCa bootstrap (2000 sims, 88.8 %      85.2 %      92.4 %      88.0 %
1999 resamples)
============================  ==========  ==========  ==========  ==========

With ``HYPOTHESIS_PROFILE=deep`` (20000 per setting) the t interval covers 95.1 / 96.2 / 95.1 / 95.8 %
and the stratified one 94.8 / 96.4 / 95.0 / 96.0 % (same column order).
(The old bootstrap's t(3) and 16-cell figures were measured once, with other seeds, by the same
code; only the 8-cell normal one is a test.)
"""

import itertools
import json
import math
import os
import warnings

import numpy as np
import pytest
import scipy.stats as st
from hypothesis import assume, given
from hypothesis import strategies as hs

from docvo.study.intervals import (
    CONFIDENCE,
    EXACT_SIGN_FLIP_CELLS,
    Interval,
    differences,
    paired_difference,
    sign_flip_test,
    t_interval,
    t_test,
)
from docvo.testing.interval_coverage import bootstrap_interval, draw, sign_flip_p, stratified_t_bounds, t_bounds

ALTERNATIVES = ("two-sided", "greater", "less")

values = hs.lists(hs.floats(-1e3, 1e3, allow_nan=False), min_size=2, max_size=60)

# ------------------------------------------------------------------------------------ t interval

#: Simulated studies per setting; ``HYPOTHESIS_PROFILE=deep`` (tests/conftest.py) runs five times as many.
SIMULATIONS = 20_000 if os.environ.get("HYPOTHESIS_PROFILE") == "deep" else 4000


@given(x=values, confidence=hs.sampled_from([0.5, 0.9, 0.95, 0.99]))
def test_t_interval_equals_scipy_ttest_1samp(x, confidence):
    """Any n >= 2 (n = 2 included), any level: the unstratified interval is
    ``scipy.stats.ttest_1samp(x, 0).confidence_interval(confidence)`` to 1e-12 of the data's scale,
    the estimate is the mean, the method "t"."""
    x = np.asarray(x)
    assume(np.ptp(x) > 1e-6 * (1 + np.abs(x).max()))  # equal values: scipy gives NaN, see the test below
    ours = t_interval(x, confidence=confidence)
    ref = st.ttest_1samp(x, 0.0).confidence_interval(confidence)
    tol = 1e-12 * (1 + np.abs(x).max())
    assert abs(ours.low - ref.low) <= tol and abs(ours.high - ref.high) <= tol
    assert ours.estimate == pytest.approx(np.mean(x), abs=tol) and ours.n == x.size and ours.method == "t"
    assert ours.confidence == confidence


@pytest.mark.parametrize("n", [2, 3, 8, 16, 32])
def test_t_interval_equals_scipy_at_study_sizes(n):
    """The sizes studies use (2 to 32 cells): bounds equal scipy's to 1e-12."""
    x = np.random.default_rng(n).normal(size=n)
    ours, ref = t_interval(x), st.ttest_1samp(x, 0.0).confidence_interval(CONFIDENCE)
    assert abs(ours.low - ref.low) <= 1e-12 and abs(ours.high - ref.high) <= 1e-12


def stratified_by_hand(x: np.ndarray, strata: list[str], confidence: float) -> tuple[float, float, float]:
    """``(mean, low, high)`` of the stratified t interval, written out: weights ``w_s = n_s / n``,
    ``var = sum_s w_s^2 s_s^2 / n_s``, ``df = var^2 / sum_s (w_s^2 s_s^2 / n_s)^2 / (n_s - 1)``."""
    n = len(x)
    var, denom = 0.0, 0.0
    for lab in sorted(set(strata)):
        xs = np.array([v for v, s in zip(x, strata) if s == lab])
        k = len(xs)
        part = (k / n) ** 2 * (np.sum((xs - xs.mean()) ** 2) / (k - 1)) / k
        var += part
        denom += part**2 / (k - 1)
    df = var**2 / denom
    half = st.t.ppf(0.5 + confidence / 2, df) * math.sqrt(var)
    mean = float(np.mean(x))
    return mean, mean - half, mean + half


@given(sizes=hs.lists(hs.integers(2, 9), min_size=2, max_size=4), seed=hs.integers(0, 2**31),
       confidence=hs.sampled_from([0.9, 0.95]))
def test_stratified_t_interval_is_the_welch_satterthwaite_formula(sizes, seed, confidence):
    """Two to four strata of 2-9 cells each, of different spreads and means, cells interleaved:
    the stratified interval equals the formula computed by hand, to 1e-12, and says "stratified t"."""
    rng = np.random.default_rng(seed)
    strata = [f"scene{i}" for i, k in enumerate(sizes) for _ in range(k)]
    x = np.concatenate([rng.normal(loc=i, scale=1 + i, size=k) for i, k in enumerate(sizes)])
    order = rng.permutation(x.size)
    x, strata = x[order], [strata[i] for i in order]
    ours = t_interval(x, strata, confidence)
    mean, low, high = stratified_by_hand(x, strata, confidence)
    tol = 1e-12 * (1 + np.abs(x).max())
    assert ours.method == "stratified t" and ours.n == x.size
    assert abs(ours.estimate - mean) <= tol and abs(ours.low - low) <= tol and abs(ours.high - high) <= tol


def test_stratification_removes_the_difference_between_scenes():
    """Two scenes whose values differ by 10 but vary little within: the stratified interval is far
    narrower than the unstratified one, whose spread is mostly the scene difference."""
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.normal(0.0, 0.1, 8), rng.normal(10.0, 0.1, 8)])
    strata = ["a"] * 8 + ["b"] * 8
    plain, strat = t_interval(x), t_interval(x, strata)
    assert strat.estimate == plain.estimate
    assert (strat.high - strat.low) < 0.1 * (plain.high - plain.low)


@pytest.mark.parametrize("strata", [["a", "a", "a", "b"], ["a"] * 4])
def test_a_single_cell_stratum_or_a_single_stratum_falls_back_to_the_plain_interval(strata):
    """A stratum with one cell has no variance to estimate, one stratum is no stratification: the
    interval is then the unstratified one (method "t")."""
    x = [0.3, 1.2, -0.4, 2.0]
    assert t_interval(x, strata) == t_interval(x)


def test_strata_must_give_one_label_per_cell():
    """A strata list of another length is a ValueError giving both counts."""
    with pytest.raises(ValueError, match="4 cells, 3 labels"):
        t_interval([1.0, 2.0, 3.0, 4.0], ["a", "a", "b"])


def test_one_cell_has_no_interval_and_equal_cells_give_the_point():
    """n = 1: the value with NaN bounds; all cells equal: low == high == the value, without warnings,
    also stratified."""
    one = t_interval([2.5])
    assert one.estimate == 2.5 and one.n == 1 and not one.has_interval and one.format() == "2.5 (n=1, no interval)"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        same = t_interval([0.25] * 9)
        strat = t_interval([0.25] * 6, ["a", "a", "a", "b", "b", "b"])
    assert same.estimate == same.low == same.high == 0.25 and same.n == 9
    assert strat.low == strat.high == 0.25


@pytest.mark.parametrize(
    "values, words",
    [([], "empty"), ([[1.0, 2.0], [3.0, 4.0]], "1-D"), ([1.0, float("nan")], "finite; index 1"),
     ([1.0, 2.0, float("inf")], "finite; index 2"), (["a", "b"], "numbers")],
)
def test_t_interval_rejects_bad_values_naming_the_problem(values, words):
    """Empty, multi-dimensional, non-finite or non-numeric values: a ValueError that says which."""
    with pytest.raises(ValueError, match=words):
        t_interval(values)


@pytest.mark.parametrize("confidence, error", [(1.5, ValueError), (0.0, ValueError), (True, TypeError), ("0.9", TypeError)])
def test_t_interval_rejects_bad_levels(confidence, error):
    """A level outside (0, 1) or not a number is refused."""
    with pytest.raises(error):
        t_interval([1.0, 2.0, 3.0], confidence=confidence)


# ------------------------------------------------------------------------------ paired difference


def test_paired_difference_is_the_t_interval_of_the_differences():
    """paired_difference(t, b, strata) is t_interval(t - b, strata) at the same level."""
    rng = np.random.default_rng(9)
    t, b = rng.normal(size=10), rng.normal(size=10)
    strata = ["a"] * 5 + ["b"] * 5
    assert paired_difference(t, b, strata, confidence=0.9) == t_interval(t - b, strata, confidence=0.9)
    assert np.array_equal(differences(t, b), t - b)


def test_pairing_by_cell_finds_an_effect_that_separate_intervals_hide():
    """The cell moves both rows by ~1 while the treatment gains 0.1: the rows' own intervals overlap
    almost entirely, the paired difference excludes 0."""
    rng = np.random.default_rng(11)
    scene = rng.normal(scale=1.0, size=16)
    baseline = scene + rng.normal(scale=0.02, size=16)
    treatment = scene + 0.1 + rng.normal(scale=0.02, size=16)
    bt, bb = t_interval(treatment), t_interval(baseline)
    overlap = min(bt.high, bb.high) - max(bt.low, bb.low)
    assert overlap > 0.8 * min(bt.high - bt.low, bb.high - bb.low)
    d = paired_difference(treatment, baseline)
    assert d.low > 0 and d.estimate == pytest.approx(np.mean(treatment - baseline))


def test_paired_difference_rejects_unequal_lengths_naming_both():
    """Pairs need equal lengths; the message gives both."""
    with pytest.raises(ValueError, match="treatment has 3, baseline has 2"):
        paired_difference([1.0, 2.0, 3.0], [1.0, 2.0])


# -------------------------------------------------------------------------------- sign-flip test


def brute_force_sign_flip(x: list[float], alternative: str) -> float:
    """The exact sign-flip p-value by enumerating all 2^n sign patterns of the sum: the share of
    patterns at least as extreme as the observed one (observed included); two-sided is twice the
    smaller one-sided share, capped at 1."""
    obs = sum(x)
    sums = [sum(s * v for s, v in zip(signs, x)) for signs in itertools.product((-1, 1), repeat=len(x))]
    greater = sum(s >= obs for s in sums) / len(sums)
    less = sum(s <= obs for s in sums) / len(sums)
    return {"greater": greater, "less": less, "two-sided": min(1.0, 2 * min(greater, less))}[alternative]


@given(x=hs.lists(hs.integers(-4, 4), min_size=2, max_size=12), alternative=hs.sampled_from(ALTERNATIVES))
def test_sign_flip_test_equals_brute_force_enumeration(x, alternative):
    """2 to 12 cells of small integer differences (so ties, zeros and equal sums are frequent, and
    every sum is exact in floating point), every alternative: the p-value equals the brute-force
    enumeration of all 2^n sign patterns exactly (all-zero differences: 1)."""
    assert sign_flip_test([float(v) for v in x], alternative) == brute_force_sign_flip(x, alternative)


@pytest.mark.parametrize("x", [0.3, -0.3, 0.0])
@pytest.mark.parametrize("alternative", ALTERNATIVES)
def test_sign_flip_test_of_one_cell_is_one(x, alternative):
    """One cell is no test (documented): p = 1 for every alternative, not scipy's error (a one-cell
    study must judge "inconclusive", not crash); two-sided this is also the enumeration's value."""
    assert sign_flip_test([x], alternative) == 1.0
    if alternative == "two-sided":
        assert brute_force_sign_flip([x], alternative) == 1.0


def test_thirteen_ties_and_three_small_wins_are_not_significant():
    """The issue's tie example: 16 cells, 13 exact zero differences and 3 small positive ones. Only
    the 2^3 signs of the non-zero cells matter; 1 of 8 is as large: p = 2 * 1/8 = 0.25 two-sided
    (the old BCa interval, [0.0031, 0.0425], excluded 0 and the claim read "holds")."""
    x = [0.0] * 13 + [0.01, 0.02, 0.03]
    assert sign_flip_test(x) == 0.25
    assert sign_flip_test(x, "greater") == 0.125
    assert t_interval(x).low < 0  # and the t interval does not exclude 0 either
    low, _ = bootstrap_interval(np.array(x), resamples=9999, seed=0)
    assert low > 0  # the old rule's interval did


def test_sign_flip_test_of_all_zeros_is_one_and_of_n_wins_is_its_floor():
    """Every difference 0: p = 1 for every alternative; n cells all positive: the smallest p there
    is, 2 * 2^-n two-sided, 2^-n one-sided."""
    for alt in ALTERNATIVES:
        assert sign_flip_test([0.0] * 8, alt) == 1.0
    assert sign_flip_test([0.5] * 6) == 2 / 64 and sign_flip_test([0.5] * 6, "greater") == 1 / 64
    assert sign_flip_test([0.5] * 6, "less") == 1.0


def test_sign_flip_test_beyond_the_exact_size_is_a_seeded_monte_carlo():
    """Above EXACT_SIGN_FLIP_CELLS cells the patterns are drawn: the same seed gives the same p, and
    it is close to the t test's (a large sample of symmetric differences)."""
    x = np.random.default_rng(3).normal(0.4, 1.0, EXACT_SIGN_FLIP_CELLS + 10)
    a, b = sign_flip_test(x, seed=1), sign_flip_test(x, seed=1)
    assert a == b and 0 < a <= 1
    assert a == pytest.approx(t_test(x), abs=0.02)


def test_sign_flip_test_rejects_an_unknown_alternative():
    """Only "two-sided", "greater" and "less"."""
    with pytest.raises(ValueError, match="alternative must be"):
        sign_flip_test([1.0, 2.0], "bigger")


@pytest.mark.parametrize("alternative", ALTERNATIVES)
def test_vectorised_sign_flip_equals_the_core(alternative):
    """The simulation's vectorised exact test (interval_coverage.sign_flip_p) gives the p-value of
    sign_flip_test on 16 continuous cells, on 16 cells with ties and zeros and on 8 cells."""
    rng = np.random.default_rng(4)
    rows = [rng.normal(0.3, 1.0, 16), rng.standard_t(3, 16), np.round(rng.normal(0.2, 1.0, 16)), rng.normal(size=8)]
    for x in rows:
        assert sign_flip_p(x[None, :], alternative)[0] == pytest.approx(sign_flip_test(x, alternative), abs=1e-12)


# ------------------------------------------------------------------------------------------ t test


@given(x=values, null=hs.floats(-10, 10), alternative=hs.sampled_from(ALTERNATIVES))
def test_t_test_equals_scipy(x, null, alternative):
    """Unstratified, any null and alternative: ``scipy.stats.ttest_1samp(x, popmean=null,
    alternative=...)``'s p-value, to 1e-9."""
    x = np.asarray(x)
    assume(np.std(x) > 1e-6 * (1 + np.abs(x).max()))
    ref = st.ttest_1samp(x, popmean=null, alternative=alternative).pvalue
    assert t_test(x, null, alternative=alternative) == pytest.approx(ref, abs=1e-9)


@given(seed=hs.integers(0, 2**31), confidence=hs.sampled_from([0.9, 0.95]))
def test_t_test_rejects_at_the_interval_bounds(seed, confidence):
    """The test and the interval are one construction, stratified too: at the interval's lower
    bound the one-sided p ("greater") is (1 - confidence) / 2, at its upper bound ("less") the same,
    and the two-sided p at either bound is 1 - confidence."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(0, 1, 5), rng.normal(2, 3, 7)])
    strata = ["a"] * 5 + ["b"] * 7
    for s in (None, strata):
        iv = t_interval(x, s, confidence)
        half = (1 - confidence) / 2
        assert t_test(x, iv.low, s, "greater") == pytest.approx(half, abs=1e-9)
        assert t_test(x, iv.high, s, "less") == pytest.approx(half, abs=1e-9)
        assert t_test(x, iv.low, s) == pytest.approx(1 - confidence, abs=1e-9)


def test_t_test_of_one_cell_or_no_spread():
    """One cell: p = 1; equal values: p 0 or 1 by which side of the null they lie (1 on it)."""
    assert t_test([3.0]) == 1.0
    assert t_test([1.0] * 5, 0.0) == 0.0 and t_test([1.0] * 5, 1.0) == 1.0
    assert t_test([1.0] * 5, 0.0, alternative="greater") == 0.0 and t_test([1.0] * 5, 0.0, alternative="less") == 1.0
    with pytest.raises(ValueError, match="alternative must be"):
        t_test([1.0, 2.0], alternative="up")


# ---------------------------------------------------------------------------- coverage by simulation


def test_vectorised_intervals_equal_the_core():
    """The simulation's vectorised t and stratified t bounds (interval_coverage) equal t_interval's on
    a few data sets, to 1e-12."""
    rng = np.random.default_rng(8)
    x = rng.standard_t(3, (5, 8))
    strata = np.array(["a"] * 4 + ["b"] * 4)
    lo, hi = t_bounds(x)
    slo, shi = stratified_t_bounds(x, strata)
    for i, row in enumerate(x):
        iv, sv = t_interval(row), t_interval(row, strata.tolist())
        assert abs(lo[i] - iv.low) <= 1e-12 and abs(hi[i] - iv.high) <= 1e-12
        assert abs(slo[i] - sv.low) <= 1e-12 and abs(shi[i] - sv.high) <= 1e-12


@pytest.mark.parametrize("n", [8, 16])
@pytest.mark.parametrize("dist", ["normal", "t3"])
def test_t_interval_covers_at_least_93_percent(n, dist):
    """SIMULATIONS seeded studies of n cells with true mean 0, normal or t(3) differences: the nominal
    95 % t interval covers 0 at least 93 % of the time (measured: 95.1 / 96.2 % at 8 cells, 95.5 /
    95.1 % at 16, normal / t(3); 93 % is 6 binomial sd below 95 %)."""
    x = draw(np.random.default_rng(100 * n + len(dist)), dist, (SIMULATIONS, n))
    low, high = t_bounds(x)
    assert np.mean((low <= 0) & (0 <= high)) >= 0.93


@pytest.mark.parametrize("n", [8, 16])
@pytest.mark.parametrize("dist", ["normal", "t3"])
def test_stratified_t_interval_covers_at_least_93_percent(n, dist):
    """Two scenes of n/2 cells each, the second's differences three times as spread: the nominal 95 %
    stratified interval (Welch-Satterthwaite df) covers 0 at least 93 % of the time (measured: 94.5 /
    97.0 % at 8 cells, 95.4 / 95.7 % at 16, normal / t(3))."""
    x = draw(np.random.default_rng(100 * n + len(dist)), dist, (SIMULATIONS, n))
    x[:, n // 2 :] *= 3.0
    low, high = stratified_t_bounds(x, np.array(["a"] * (n // 2) + ["b"] * (n // 2)))
    assert np.mean((low <= 0) & (0 <= high)) >= 0.93


def test_the_old_bca_bootstrap_fails_the_coverage_check():
    """The check can fail: the old BCa bootstrap (interval_coverage.bootstrap_interval, 1999 resamples), on
    2000 seeded studies of 8 normal cells, covers the true mean less than 93 % of the time (measured:
    88.8 %, 4 binomial sd below 93 %; the issue measured 88.9 % on 800 with 9999 resamples)."""
    x = draw(np.random.default_rng(15), "normal", (2000, 8))
    bounds = np.array([bootstrap_interval(row, resamples=1999, seed=i) for i, row in enumerate(x)])
    assert np.mean((bounds[:, 0] <= 0) & (0 <= bounds[:, 1])) < 0.93


# ------------------------------------------------------------------------------------- Interval


def test_interval_round_trips_through_strict_json():
    """to_dict writes None for missing bounds (strict JSON), from_dict restores the same record."""
    for iv in (t_interval([1.0]), t_interval([1.0, 4.0, 2.0]), t_interval([1.0, 4.0, 2.0, 3.0], ["a", "a", "b", "b"])):
        d = json.loads(json.dumps(iv.to_dict(), allow_nan=False))
        assert set(d) == {"estimate", "low", "high", "n", "confidence", "method"}
        back = Interval.from_dict(d)
        assert back.to_dict() == iv.to_dict() and back.has_interval == iv.has_interval
    assert t_interval([1.0]).to_dict()["low"] is None


def test_interval_from_dict_names_missing_keys():
    """A dict without some keys is a ValueError naming them."""
    with pytest.raises(ValueError, match="missing: n, method"):
        Interval.from_dict({"estimate": 1.0, "low": 0.0, "high": 2.0, "confidence": 0.95})


def test_interval_excludes_and_within():
    """excludes(x): x outside [low, high]; within(lo, hi): [low, high] inside [lo, hi]; both False
    without an interval."""
    iv = Interval(estimate=0.5, low=0.2, high=0.8, n=10, method="t")
    assert iv.excludes(0.1) and iv.excludes(0.9) and not iv.excludes(0.2) and not iv.excludes(0.5)
    assert iv.within(0.2, 0.8) and iv.within(0.0, 1.0) and not iv.within(0.3, 1.0) and not iv.within(0.0, 0.7)
    none = Interval(estimate=0.5, low=math.nan, high=math.nan, n=1, method="t")
    assert not none.excludes(100.0) and not none.within(-1e9, 1e9)
    assert iv.confidence == CONFIDENCE


def test_interval_format():
    """format(spec, scale, unit): the scaled estimate with its unit, then the bracketed bounds."""
    iv = Interval(estimate=0.34, low=0.281, high=0.403, n=100, method="t")
    assert iv.format(".1f", 100, " %") == "34.0 % [28.1, 40.3]"
    assert iv.format() == "0.34 [0.281, 0.403]"
    none = Interval(estimate=3.21, low=math.nan, high=math.nan, n=1, method="t")
    assert none.format(".2f", unit=" m") == "3.21 m (n=1, no interval)"


@pytest.mark.parametrize(
    "kwargs",
    [{"low": 0.8, "high": 0.2}, {"low": math.nan, "high": 0.8}, {"estimate": math.nan}, {"low": -math.inf}, {"n": -1},
     {"n": 2.0}, {"confidence": 1.0}, {"method": ""}],
)
def test_interval_rejects_inconsistent_records(kwargs):
    """Reversed or half-missing bounds, a non-finite estimate, a bad n, level or method are refused."""
    fields = {"estimate": 0.5, "low": 0.2, "high": 0.8, "n": 10, "method": "t"} | kwargs
    with pytest.raises(ValueError):
        Interval(**fields)
