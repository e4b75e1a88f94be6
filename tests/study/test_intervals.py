"""Intervals of docvo.study.intervals: Wilson and BCa bootstrap equal scipy.stats', the bootstrap
covers the true mean at about its nominal rate, pairing by seed narrows a difference, and the
Interval record round-trips through strict JSON."""

import json
import math
import warnings

import numpy as np
import pytest
import scipy.stats as st
from hypothesis import given, settings
from hypothesis import strategies as hs

from docvo.study.intervals import (
    CONFIDENCE,
    Interval,
    bootstrap_interval,
    paired_difference,
    wilson_interval,
)

# ---------------------------------------------------------------------------------------- Wilson


@pytest.mark.parametrize("confidence", [0.5, 0.9, 0.95, 0.99])
def test_wilson_equals_scipy_on_a_grid(confidence):
    """Every k of every n <= 25 (k = 0, k = n and n = 1 included): bounds equal scipy's to 1e-12."""
    for n in range(1, 26):
        for k in range(n + 1):
            ours = wilson_interval(k, n, confidence)
            ref = st.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
            assert ours.estimate == k / n and ours.n == n and ours.method == "wilson"
            assert abs(ours.low - ref.low) <= 1e-12 and abs(ours.high - ref.high) <= 1e-12, (k, n)
            assert ours.confidence == confidence


@settings(max_examples=200, deadline=None)
@given(n=hs.integers(1, 5000), frac=hs.floats(0, 1), confidence=hs.floats(0.01, 0.999))
def test_wilson_equals_scipy_anywhere(n, frac, confidence):
    """Any n up to 5000, any k, any level: bounds equal scipy's to 1e-12 and contain k / n."""
    k = round(frac * n)
    ours = wilson_interval(k, n, confidence)
    ref = st.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    assert abs(ours.low - ref.low) <= 1e-12 and abs(ours.high - ref.high) <= 1e-12
    assert 0.0 <= ours.low <= ours.estimate <= ours.high <= 1.0


@pytest.mark.parametrize(
    "args, error",
    [
        ((3, 2), ValueError),
        ((-1, 2), ValueError),
        ((0, 0), ValueError),
        ((1.0, 2), TypeError),
        ((1, 2.5), TypeError),
        ((True, 2), TypeError),
        ((1, 2, 1.0), ValueError),
        ((1, 2, 0.0), ValueError),
    ],
)
def test_wilson_rejects_bad_counts_and_levels(args, error):
    """Counts outside 0 <= k <= n, n < 1, non-integers and levels outside (0, 1) are refused."""
    with pytest.raises(error):
        wilson_interval(*args)


# ------------------------------------------------------------------------------------- bootstrap


@pytest.mark.parametrize("n", [2, 3, 5, 16, 50, 300])
def test_bootstrap_equals_scipy_bca_on_the_same_random_stream(n):
    """Given scipy the same generator (default_rng(seed)), scipy draws the same resamples: the BCa
    bounds then agree to rounding (1e-12 of the spread), whatever the block size of the draws."""
    x = np.random.default_rng(n).lognormal(size=n)
    ours = bootstrap_interval(x, confidence=0.9, resamples=4999, seed=7)
    ref = st.bootstrap(
        (x,), np.mean, method="BCa", confidence_level=0.9, n_resamples=4999, rng=np.random.default_rng(7)
    ).confidence_interval
    tol = 1e-12 * (x.max() - x.min())
    assert abs(ours.low - ref.low) <= tol and abs(ours.high - ref.high) <= tol
    assert ours.estimate == pytest.approx(x.mean(), abs=1e-15 * abs(x).max()) and ours.n == n


@pytest.mark.parametrize("dist", ["normal", "lognormal"])
@pytest.mark.parametrize("n", [4, 8, 16, 50])
def test_bootstrap_agrees_with_scipy_bca_within_monte_carlo_error(dist, n):
    """With independent random streams, each interval endpoint is a Monte-Carlo estimate.

    For a near-normal bootstrap distribution of sd ``s`` (width ``3.92 s`` at 95 %), the 2.5 %
    quantile of ``B`` resamples has sd ``sqrt(0.025 * 0.975 / B) / phi(1.96) * s = 2.67 s / sqrt(B)``,
    and the estimated bias correction ``z0`` (sd ``0.5 / sqrt(B) / phi(0)``) moves it by about
    ``1.25 s / sqrt(B)`` more: ``2.95 s / sqrt(B)``, 0.17 % of the width at ``B = 200000``. The
    skewed samples' upper endpoints sit where the bootstrap density is thinner: measured over 10
    seeds at ``B = 100000``, their sd reaches 0.65 % of the width (0.46 % at ``B = 200000``), so
    the difference of two independent estimates has sd of at most 0.65 %. The tolerance, 3 % of
    scipy's width, is over 4.5 of those sd; the BCa corrections themselves move the endpoints of
    the skewed samples by 5-24 % of the width from the plain percentile interval (and the
    same-stream test above checks them to rounding). At n = 4 the bootstrap means are atoms and
    both endpoints usually fall on the same one.
    """
    x = getattr(np.random.default_rng(100 + n), dist)(size=n)
    ours = bootstrap_interval(x, resamples=200_000, seed=1)
    ref = st.bootstrap(
        (x,), np.mean, method="BCa", n_resamples=200_000, rng=np.random.default_rng(12345)
    ).confidence_interval
    width = ref.high - ref.low
    assert abs(ours.low - ref.low) <= 0.03 * width and abs(ours.high - ref.high) <= 0.03 * width


def test_bca_differs_from_the_percentile_interval_on_skewed_data():
    """On a skewed sample the BCa upper bound moves away from the plain percentile bound by far more
    than the 3 % tolerance above (about half the width here): the corrections are not negligible."""
    x = np.random.default_rng(3).lognormal(sigma=1.2, size=16)
    ours = bootstrap_interval(x, resamples=100_000, seed=1)
    pct = st.bootstrap(
        (x,), np.mean, method="percentile", n_resamples=100_000, rng=np.random.default_rng(1)
    ).confidence_interval
    width = pct.high - pct.low
    assert abs(ours.high - pct.high) > 0.05 * width


def test_bootstrap_covers_the_true_mean_at_about_its_level():
    """400 normal samples of n = 16 (fixed seeds): the 95 % BCa interval covers the true mean in
    88-99 % of them (BCa undercovers a little at n = 16, about 92 %; 400 draws give a binomial sd
    of 1.3 %)."""
    rng = np.random.default_rng(2024)
    covered = 0
    for i in range(400):
        x = rng.normal(loc=3.0, scale=2.0, size=16)
        iv = bootstrap_interval(x, resamples=2000, seed=i)
        covered += iv.low <= 3.0 <= iv.high
    assert 0.88 <= covered / 400 <= 0.99


@pytest.mark.parametrize("n, lo, hi", [(3, 0.62, 0.80), (4, 0.73, 0.89), (8, 0.83, 0.95)])
def test_bootstrap_undercovers_on_few_cells_as_documented(n, lo, hi):
    """The README's figures for campaigns of few cells: 300 normal samples (fixed seeds) of n = 3,
    4 and 8 give a 95 % BCa coverage of 71 %, 82 % and 89 % (binomial sd about 2.5 %; the
    bounds are about 3 sd wide), so verdicts over 2-4 seeds are weak evidence."""
    rng = np.random.default_rng(1)
    covered = sum(bool(bootstrap_interval(rng.normal(0.0, 1.0, n), resamples=1999, seed=k).excludes(0.0)) is False
                  for k in range(300))
    assert lo <= covered / 300 <= hi, covered / 300


def test_bootstrap_is_deterministic_for_a_seed():
    """The same seed gives the same interval; another seed gives other bounds."""
    x = np.random.default_rng(0).normal(size=12)
    a, b = bootstrap_interval(x, seed=5), bootstrap_interval(x, seed=5)
    c = bootstrap_interval(x, seed=6)
    assert a == b and (a.low, a.high) != (c.low, c.high)


def test_bootstrap_of_one_value_has_no_interval():
    """n = 1: the mean is the value, the bounds are NaN, and the record says so."""
    iv = bootstrap_interval([2.5])
    assert iv.estimate == 2.5 and iv.n == 1 and math.isnan(iv.low) and math.isnan(iv.high)
    assert not iv.has_interval and iv.format() == "2.5 (n=1, no interval)"


def test_bootstrap_of_equal_values_is_that_point_without_warnings():
    """All values equal: low == high == the value, no NaN and no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        iv = bootstrap_interval([0.25] * 9)
    assert iv.estimate == iv.low == iv.high == 0.25 and iv.n == 9


@pytest.mark.parametrize(
    "values, words",
    [
        ([], "empty"),
        ([[1.0, 2.0], [3.0, 4.0]], "1-D"),
        ([1.0, float("nan")], "finite; index 1"),
        ([1.0, 2.0, float("inf")], "finite; index 2"),
        (["a", "b"], "numbers"),
    ],
)
def test_bootstrap_rejects_bad_values_naming_the_problem(values, words):
    """Empty, multi-dimensional, non-finite or non-numeric values: a ValueError that says which."""
    with pytest.raises(ValueError, match=words):
        bootstrap_interval(values)


@pytest.mark.parametrize("kwargs", [{"resamples": 0}, {"seed": -1}, {"confidence": 1.5}])
def test_bootstrap_rejects_bad_options(kwargs):
    """No resamples, a negative seed or a level outside (0, 1) are refused."""
    with pytest.raises(ValueError):
        bootstrap_interval([1.0, 2.0, 3.0], **kwargs)


# ------------------------------------------------------------------------------ paired difference


def test_paired_difference_is_the_bootstrap_of_the_differences():
    """paired_difference(t, b) is bootstrap_interval(t - b) with the same options."""
    rng = np.random.default_rng(9)
    t, b = rng.normal(size=10), rng.normal(size=10)
    assert paired_difference(t, b, confidence=0.9, resamples=999, seed=4) == bootstrap_interval(
        t - b, confidence=0.9, resamples=999, seed=4
    )


def test_pairing_by_seed_finds_an_effect_that_separate_intervals_hide():
    """The seed moves both rows by ~1 while the treatment gains 0.1: the rows' own intervals
    overlap almost entirely, the paired difference excludes 0."""
    rng = np.random.default_rng(11)
    scene = rng.normal(scale=1.0, size=16)
    baseline = scene + rng.normal(scale=0.02, size=16)
    treatment = scene + 0.1 + rng.normal(scale=0.02, size=16)
    bt, bb = bootstrap_interval(treatment), bootstrap_interval(baseline)
    overlap = min(bt.high, bb.high) - max(bt.low, bb.low)
    assert overlap > 0.8 * min(bt.high - bt.low, bb.high - bb.low)
    d = paired_difference(treatment, baseline)
    assert d.excludes(0.0) and d.low > 0 and d.estimate == pytest.approx(np.mean(treatment - baseline))


def test_paired_difference_rejects_unequal_lengths_naming_both():
    """Pairs need equal lengths; the message gives both."""
    with pytest.raises(ValueError, match="treatment has 3, baseline has 2"):
        paired_difference([1.0, 2.0, 3.0], [1.0, 2.0])


# ------------------------------------------------------------------------------------- Interval


def test_interval_round_trips_through_strict_json():
    """to_dict writes None for missing bounds (strict JSON), from_dict restores the same record."""
    for iv in (wilson_interval(3, 10), bootstrap_interval([1.0]), bootstrap_interval([1.0, 4.0, 2.0])):
        d = json.loads(json.dumps(iv.to_dict(), allow_nan=False))
        assert set(d) == {"estimate", "low", "high", "n", "confidence", "method"}
        back = Interval.from_dict(d)
        assert back.to_dict() == iv.to_dict() and back.has_interval == iv.has_interval
    assert bootstrap_interval([1.0]).to_dict()["low"] is None


def test_interval_from_dict_names_missing_keys():
    """A dict without some keys is a ValueError naming them."""
    with pytest.raises(ValueError, match="missing: n, method"):
        Interval.from_dict({"estimate": 1.0, "low": 0.0, "high": 2.0, "confidence": 0.95})


def test_interval_excludes_and_within():
    """excludes(x): x outside [low, high]; within(lo, hi): [low, high] inside [lo, hi]; both False
    without an interval."""
    iv = Interval(estimate=0.5, low=0.2, high=0.8, n=10, method="test")
    assert iv.excludes(0.1) and iv.excludes(0.9) and not iv.excludes(0.2) and not iv.excludes(0.5)
    assert iv.within(0.2, 0.8) and iv.within(0.0, 1.0) and not iv.within(0.3, 1.0) and not iv.within(0.0, 0.7)
    none = Interval(estimate=0.5, low=math.nan, high=math.nan, n=1, method="test")
    assert not none.excludes(100.0) and not none.within(-1e9, 1e9)
    assert iv.confidence == CONFIDENCE


def test_interval_format():
    """format(spec, scale, unit): the scaled estimate with its unit, then the bracketed bounds."""
    iv = Interval(estimate=0.34, low=0.281, high=0.403, n=100, method="wilson")
    assert iv.format(".1f", 100, " %") == "34.0 % [28.1, 40.3]"
    assert iv.format() == "0.34 [0.281, 0.403]"
    none = Interval(estimate=3.21, low=math.nan, high=math.nan, n=1, method="bca bootstrap")
    assert none.format(".2f", unit=" m") == "3.21 m (n=1, no interval)"


@pytest.mark.parametrize(
    "kwargs",
    [
        {"low": 0.8, "high": 0.2},
        {"low": math.nan, "high": 0.8},
        {"estimate": math.nan},
        {"low": -math.inf},
        {"n": -1},
        {"n": 2.0},
        {"confidence": 1.0},
        {"method": ""},
    ],
)
def test_interval_rejects_inconsistent_records(kwargs):
    """Reversed or half-missing bounds, a non-finite estimate, a bad n, level or method are refused."""
    fields = {"estimate": 0.5, "low": 0.2, "high": 0.8, "n": 10, "method": "test"} | kwargs
    with pytest.raises(ValueError):
        Interval(**fields)
