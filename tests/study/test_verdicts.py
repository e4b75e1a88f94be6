"""Verdicts of docvo.study.verdicts: every branch of the stated rule, claim and margin validation,
Holm and Benjamini-Hochberg against literal implementations and published examples, the plan of
``cells_needed`` against a Monte Carlo power simulation, ``judge_family``'s records, and by
simulation the rate of directional verdicts when nothing is true (where the old rule, kept in
``old_rule.py``, fails).

Measured rate of directional verdicts ("holds"/"reversed", "below margin" variants included) with no
true effect, seeded simulations (binomial sd about 0.35 % at 4000):

=========================================  ==========  ==========  ==========  ==========
rule                                       8 normal    8 t(3)      16 normal   16 t(3)
=========================================  ==========  ==========  ==========  ==========
new, one claim (4000)                      4.15 %      3.65 %      5.00 %      4.45 %
new, family of 10, any claim, Holm (4000)  0 %         0 %         5.40 %      4.78 %
old (BCa, low > 0), one claim (2000)       11.95 %     15.35 %     7.65 %      12.3 %
old, family of 10, any claim (300)         69 %        83 %        58 %        73 %
=========================================  ==========  ==========  ==========  ==========

With ``HYPOTHESIS_PROFILE=deep`` (20000): one claim 4.18 / 3.62 / 4.90 / 4.25 %, a family of 10
0 / 0 / 5.02 / 4.65 % (same column order).
(Only the old rule's 8-cell normal single-claim figure is a test; its other figures were measured
once by the same code, the families with 999 resamples.)  The family rate is bounded by Bonferroni's
1 - 0.995^10 = 4.9 % for an exact test; 5.40 % is that within 1.5 binomial sd.

At 8 cells a family of 10 cannot give a directional verdict at all: the smallest two-sided
sign-flip p there is 2 / 2^8 = 0.0078, above Holm's first threshold 0.05 / 10.
"""

import json
import math
import os

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as hs
from scipy import stats as st

from docvo.study.intervals import Interval, sign_flip_test, t_interval, t_test
from docvo.study.verdicts import (
    ALPHA,
    RULE,
    VERDICTS,
    Claim,
    ClaimTest,
    benjamini_hochberg,
    cells_needed,
    claim_tests,
    holm,
    judge_family,
    tost_p_value,
    verdict,
)
from docvo.testing.interval_coverage import bootstrap_interval, directional, draw, holm_rows, old_verdict

#: Simulated studies per setting; ``HYPOTHESIS_PROFILE=deep`` (tests/conftest.py) runs five times as many.
SIMULATIONS = 20_000 if os.environ.get("HYPOTHESIS_PROFILE") == "deep" else 4000


def iv(low: float, high: float) -> Interval:
    """An oriented difference with the given bounds (estimate at the midpoint)."""
    return Interval(estimate=(low + high) / 2, low=low, high=high, n=16, method="t")


NO_INTERVAL = Interval(estimate=0.3, low=math.nan, high=math.nan, n=1, method="t")

# --------------------------------------------------------------------------------------- verdict


@pytest.mark.parametrize(
    "low, high, p, p_tost, expected",
    [
        (0.12, 0.5, 0.01, 1.0, "holds"),  # above 0, reaches past the margin 0.1
        (0.01, 0.5, 0.01, 0.01, "holds"),  # holds wins over no effect; the interval is not all below the margin
        (0.01, 0.08, 0.01, 0.01, "holds, below margin"),  # real, too small to count
        (0.01, 0.1, 0.01, 1.0, "holds"),  # high == margin is not below it
        (-0.5, -0.01, 0.01, 1.0, "reversed"),
        (-0.08, -0.01, 0.01, 1.0, "reversed, below margin"),
        (-0.05, 0.05, 0.5, 0.01, "no effect"),  # the two one-sided tests reject
        (-0.05, 0.05, 0.5, 0.05, "no effect"),  # p <= alpha counts
        (-0.2, 0.3, 0.5, 0.5, "inconclusive"),
        (0.01, 0.5, 0.06, 1.0, "inconclusive"),  # excludes 0, but the adjusted p does not reject
        (0.01, 0.5, 0.06, 0.01, "no effect"),  # ... and then the two one-sided tests decide
        (-0.1, 0.3, 0.01, 1.0, "inconclusive"),  # p rejects, the interval straddles 0
        (0.01, 0.5, 0.05, 1.0, "holds"),  # p == alpha is significant
    ],
)
def test_superiority_every_branch(low, high, p, p_tost, expected):
    """Superiority, margin 0.1: significant (adjusted p <= alpha) with the interval above 0 holds ("below
    margin" when high < margin), below 0 reversed (likewise when low > -margin); otherwise no effect when
    the adjusted two one-sided tests reject, else inconclusive."""
    assert verdict("superiority", 0.1, iv(low, high), p, p_tost) == expected


@pytest.mark.parametrize(
    "low, high, p, expected",
    [
        (-0.05, 0.05, 0.01, "holds"),  # not worse by the margin, not better either
        (0.02, 0.3, 0.001, "holds, better"),  # better beyond 0: "holds, better", never "reversed"
        (0.2, 0.6, 0.001, "holds, better"),  # better beyond the margin too
        (-0.5, -0.2, 0.001, "reversed"),  # worse by more than the margin
        (-0.2, 0.1, 0.5, "inconclusive"),
        (-0.05, 0.05, 0.06, "inconclusive"),  # not significant after adjustment
    ],
)
def test_non_inferiority_every_branch(low, high, p, expected):
    """Non-inferiority, margin 0.1: significant with the mean above -margin holds ("holds, better" when
    the interval lies above 0), significant with the mean below -margin is reversed, else inconclusive;
    the two one-sided tests play no part."""
    assert verdict("non-inferiority", 0.1, iv(low, high), p, 0.0) == expected


bounds = hs.tuples(hs.floats(-2, 2), hs.floats(0, 2)).map(lambda t: (t[0], t[0] + t[1]))


@given(b=bounds, margin=hs.floats(0.01, 1), p=hs.floats(0, 1), p_tost=hs.floats(0, 1),
       kind=hs.sampled_from(["superiority", "non-inferiority"]))
def test_a_directional_verdict_needs_significance_and_an_interval_on_its_side(b, margin, p, p_tost, kind):
    """For any interval, margin and p-values: the verdict is one of VERDICTS; "holds"/"reversed" (any
    variant) only with adjusted p <= alpha; a superiority "holds" only with the interval above 0 and
    "reversed" only below 0; "below margin" only with the interval inside (-margin, margin); a
    non-inferiority claim whose interval lies above 0 (better) is never "reversed"."""
    low, high = b
    v = verdict(kind, margin, iv(low, high), p, p_tost)
    assert v in VERDICTS
    if v.startswith(("holds", "reversed")):
        assert p <= ALPHA
    if kind == "superiority":
        assert v != "holds, better"
        if v.startswith("holds"):
            assert low > 0
        if v.startswith("reversed"):
            assert high < 0
        if v.endswith("below margin"):
            assert -margin < low and high < margin
        if v == "no effect":
            assert p_tost <= ALPHA
    else:
        assert v not in ("holds, below margin", "reversed, below margin", "no effect")
        if low > 0:
            assert v != "reversed"


@pytest.mark.parametrize("kind", ["superiority", "non-inferiority"])
def test_no_interval_is_inconclusive(kind):
    """One cell: no interval, whatever the p-values -> inconclusive."""
    assert verdict(kind, 0.1, NO_INTERVAL, 0.0, 0.0) == "inconclusive"


@pytest.mark.parametrize(
    "kind, margin, error",
    [("improves", 0.1, ValueError), ("equivalent", 0.1, ValueError), ("superiority", 0.0, ValueError),
     ("superiority", -0.1, ValueError), ("superiority", math.inf, ValueError), ("superiority", math.nan, ValueError),
     ("non-inferiority", True, TypeError), ("non-inferiority", "0.1", TypeError)],
)
def test_verdict_rejects_old_kinds_and_bad_margins(kind, margin, error):
    """The old kinds ("improves", "equivalent") and a margin that is not a finite number > 0 are refused."""
    with pytest.raises(error):
        verdict(kind, margin, iv(0.1, 0.2), 0.01)


def test_verdicts_are_the_listed_ones_and_the_rule_is_stated():
    """VERDICTS lists the seven outcomes; RULE (printed in every report) names each of them, the
    margin, both adjustments and the confirmatory range."""
    assert VERDICTS == ("holds", "holds, below margin", "holds, better", "reversed", "reversed, below margin", "no effect",
                        "inconclusive")
    for word in ("holds", "below margin", "holds, better", "reversed", "no effect", "inconclusive", "margin", "Holm",
                 "Benjamini-Hochberg", "sign-flip", "1000", "exploratory", "non-inferiority", "superiority"):
        assert word in RULE, word


# ----------------------------------------------------------------------------------------- Claim


def claim(**kw) -> Claim:
    fields = {"name": "doc-plus", "statement": "DOC+ lowers the RTE of DOC", "metric": "rte", "treatment": "doc+",
              "baseline": "doc", "better": "lower", "margin": 0.05} | kw
    return Claim(**fields)


@pytest.mark.parametrize(
    "kw, error",
    [({"better": "smaller"}, ValueError), ({"kind": "improves"}, ValueError), ({"kind": "equivalent"}, ValueError),
     ({"margin": 0.0}, ValueError), ({"margin": -1.0}, ValueError), ({"margin": math.nan}, ValueError),
     ({"margin": math.inf}, ValueError), ({"margin": True}, TypeError), ({"margin": "0.05"}, TypeError),
     ({"primary": 1}, TypeError), ({"primary": "yes"}, TypeError), ({"name": ""}, ValueError), ({"metric": "  "}, ValueError),
     ({"baseline": "doc+"}, ValueError)],
)
def test_bad_claims_are_rejected(kw, error):
    """Unknown direction, the old or unknown kinds, a margin that is not a finite number > 0 (no
    margin at all included), a primary flag that is not a bool, empty names and a row compared with
    itself are refused."""
    with pytest.raises(error):
        claim(**kw)


def test_a_claim_needs_a_declared_margin():
    """Without a margin (the default 0) a claim is refused: every claim declares the smallest
    difference that counts."""
    with pytest.raises(ValueError, match="margin must be finite and > 0"):
        Claim("c", "s", "m", "a", "b", "lower")


def test_claim_on_another_metric_is_secondary_with_its_own_margin():
    """Claim.on(metric, margin) keeps the claim's rows, direction, kind and name, with the new metric
    and margin, secondary unless told otherwise."""
    c = claim(kind="non-inferiority")
    s = c.on("ate_rmse_m", 0.003)
    assert (s.name, s.statement, s.treatment, s.baseline, s.better, s.kind) == (c.name, c.statement, c.treatment, c.baseline,
                                                                                c.better, c.kind)
    assert (s.metric, s.margin, s.primary) == ("ate_rmse_m", 0.003, False)
    assert c.on("x", 1.0, primary=True).primary is True
    with pytest.raises(ValueError):
        c.on("x", 0.0)


def test_orientation_follows_the_papers_direction():
    """ClaimTest.oriented: positive = treatment better, baseline - treatment when lower is better,
    treatment - baseline when higher is; rows of other lengths name both lengths."""
    t, b = [1.0, 2.0, 3.5, 4.0], [2.0, 2.5, 4.0, 5.0]
    assert ClaimTest(claim(better="lower"), t, b).oriented().tolist() == [1.0, 0.5, 0.5, 1.0]
    assert ClaimTest(claim(better="higher"), t, b).oriented().tolist() == [-1.0, -0.5, -0.5, -1.0]
    with pytest.raises(ValueError, match="treatment has 2, baseline has 3"):
        ClaimTest(claim(), [1.0, 2.0], [1.0, 2.0, 3.0]).oriented()


# ----------------------------------------------------------------------------- Holm and BH


def holm_literal(p: list[float], alpha: float) -> set[int]:
    """Holm's step-down procedure as published (Holm 1979): sort ascending; reject while
    ``p_(k) <= alpha / (m - k + 1)``, stop at the first that is not."""
    m = len(p)
    rejected = set()
    for k, i in enumerate(sorted(range(m), key=lambda i: p[i]), start=1):
        if p[i] > alpha / (m - k + 1):
            break
        rejected.add(i)
    return rejected


def bh_literal(p: list[float], alpha: float) -> set[int]:
    """Benjamini-Hochberg's step-up procedure as published (1995): the largest k with
    ``p_(k) <= k alpha / m``; reject the k smallest."""
    m = len(p)
    order = sorted(range(m), key=lambda i: p[i])
    k = max((k for k in range(1, m + 1) if p[order[k - 1]] <= k * alpha / m), default=0)
    return set(order[:k])


p_lists = hs.lists(hs.floats(0.0, 1.0), min_size=1, max_size=30)


def off_the_thresholds(p: list[float], alpha: float) -> bool:
    """No p within rounding of a threshold ``j alpha / m`` or ``alpha / j`` (where ``p * k <= alpha`` and
    ``p <= alpha / k`` may round apart)."""
    m = len(p)
    cuts = [alpha * j / m for j in range(1, m + 1)] + [alpha / j for j in range(1, m + 1)]
    return all(abs(v - c) > 1e-12 for v in p for c in cuts)


@given(p=p_lists, alpha=hs.sampled_from([0.01, 0.05, 0.1, 0.2]))
def test_holm_rejects_what_the_literal_procedure_rejects(p, alpha):
    """Any p-values (ties included), any level: the hypotheses with Holm-adjusted p <= alpha are
    exactly those the step-down procedure rejects; adjusted p lie in [p, 1]."""
    assume(off_the_thresholds(p, alpha))
    adj = holm(p)
    assert {i for i, a in enumerate(adj) if a <= alpha} == holm_literal(p, alpha)
    assert np.all(adj >= np.asarray(p)) and np.all(adj <= 1.0)


@given(p=p_lists, alpha=hs.sampled_from([0.01, 0.05, 0.1, 0.2]))
def test_benjamini_hochberg_rejects_what_the_literal_procedure_rejects(p, alpha):
    """Any p-values, any level: the hypotheses with BH-adjusted p <= alpha are exactly those the
    step-up procedure rejects; the adjusted p equal ``min_{j >= i} m p_(j) / j`` capped at 1."""
    assume(off_the_thresholds(p, alpha))
    adj = benjamini_hochberg(p)
    assert {i for i, a in enumerate(adj) if a <= alpha} == bh_literal(p, alpha)
    m, order = len(p), np.argsort(p, kind="stable")
    expected = np.empty(m)
    for rank, i in enumerate(order, start=1):
        expected[i] = min(1.0, min(p[order[j - 1]] * m / j for j in range(rank, m + 1)))
    assert np.allclose(adj, expected, rtol=1e-12, atol=0)


def test_holm_worked_example():
    """The worked example of the Holm-Bonferroni method (Wikipedia, "Example"): p = 0.01, 0.04, 0.03,
    0.005 at alpha 0.05 rejects the first and the fourth; adjusted 0.03, 0.06, 0.06, 0.02."""
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02], abs=1e-15)
    assert holm_literal([0.01, 0.04, 0.03, 0.005], 0.05) == {0, 3}


BH_1995 = [0.0001, 0.0004, 0.0019, 0.0095, 0.0201, 0.0278, 0.0298, 0.0344, 0.0459, 0.3240, 0.4262, 0.5719, 0.6528, 0.7590, 1.0]


def test_benjamini_hochberg_and_holm_on_the_1995_example():
    """Benjamini and Hochberg's (1995) example of 15 p-values at q = 0.05: BH rejects the four
    smallest, Holm (a Bonferroni-type procedure) the three smallest."""
    assert np.flatnonzero(benjamini_hochberg(BH_1995) <= 0.05).tolist() == [0, 1, 2, 3]
    assert np.flatnonzero(holm(BH_1995) <= 0.05).tolist() == [0, 1, 2]
    assert benjamini_hochberg(BH_1995)[3] == pytest.approx(0.0095 * 15 / 4)


def test_vectorised_holm_equals_the_core():
    """The simulation's row-wise Holm (stats_simulation.holm_rows) equals holm on each row, ties included."""
    p = np.random.default_rng(1).choice([0.001, 0.004, 0.01, 0.03, 0.2, 1.0], size=(50, 10))
    assert np.array_equal(holm_rows(p), np.stack([holm(r) for r in p]))


def test_empty_families_adjust_to_nothing():
    """No p-values: both adjustments give an empty array."""
    assert holm([]).size == 0 and benjamini_hochberg([]).size == 0


# --------------------------------------------------------------------------------- cells_needed


def t_test_power(n: int, effect: float, alpha: float, simulations: int, seed: int) -> float:
    """The share of ``simulations`` normal samples of ``n`` cells (mean ``effect``, sd 1) that the
    two-sided t test rejects at ``alpha``."""
    x = np.random.default_rng(seed).normal(effect, 1.0, (simulations, n))
    t = x.mean(1) / (x.std(1, ddof=1) / math.sqrt(n))
    return float(np.mean(np.abs(t) >= st.t.ppf(1 - alpha / 2, n - 1)))


@pytest.mark.parametrize("sd, margin, alpha", [(1.0, 1.0, 0.05), (2.0, 1.0, 0.05), (1.0, 1.0, 0.005)])
def test_cells_needed_gives_80_percent_power_by_simulation(sd, margin, alpha):
    """20000 simulated studies at the planned size n (true difference = the margin, normal cells):
    the t test's power is at least 80 % within 3 Monte Carlo sd (0.28 %), and at n - 1 it is below
    80 % within the same (n is the fewest)."""
    n = cells_needed(sd, margin, alpha)
    se = 3 * math.sqrt(0.8 * 0.2 / 20_000)
    assert t_test_power(n, margin / sd, alpha, 20_000, seed=n) >= 0.8 - se
    if n > max(2, math.ceil(1 - math.log2(alpha))):
        assert t_test_power(n - 1, margin / sd, alpha, 20_000, seed=n + 1) < 0.8 + se


@pytest.mark.parametrize("alpha, floor", [(0.05, 6), (0.01, 8), (0.005, 9)])
def test_cells_needed_never_goes_below_what_the_sign_flip_test_can_reject(alpha, floor):
    """With no spread (or a huge effect) the plan is the fewest cells at which the exact sign-flip
    test can reach alpha at all: ``floor`` cells all in one direction give two-sided p <= alpha,
    ``floor - 1`` do not."""
    assert cells_needed(0.0, 1.0, alpha) == floor and cells_needed(1e-6, 1.0, alpha) == floor
    assert sign_flip_test([1.0] * floor) <= alpha < sign_flip_test([1.0] * (floor - 1))


def test_cells_needed_rejects_bad_input_and_caps_at_the_limit():
    """A negative or non-finite sd and a margin <= 0 are refused; an effect too small for ``limit``
    cells gives ``limit``."""
    for sd in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="sd must be"):
            cells_needed(sd, 1.0)
    with pytest.raises(ValueError, match="margin"):
        cells_needed(1.0, 0.0)
    assert cells_needed(1000.0, 1.0, limit=50) == 50


# --------------------------------------------------------------------------------- judge_family

CELLS = 8
STRATA = ["street"] * 4 + ["room"] * 4


@pytest.fixture
def rows():
    """Per-cell values of rows over 8 cells (two scenes): a shared cell effect, plus a clear
    improvement (lower is better) of 0.2, a worsening of 0.2, and equality up to tiny noise."""
    rng = np.random.default_rng(42)
    cell = rng.normal(1.0, 0.3, CELLS) + np.repeat([0.0, 1.0], 4)

    def noise() -> np.ndarray:
        return rng.normal(0.0, 0.01, CELLS)

    return {"doc": cell + noise(), "doc+": cell - 0.2 + noise(), "worse": cell + 0.2 + noise(), "same": cell + noise()}


def judge_one(c: Claim, rows: dict, strata=STRATA) -> dict:
    (out,) = judge_family(claim_tests([c], rows, strata), confirmatory=True)
    return out


def test_judge_clear_effects(rows):
    """A 0.2 lower error in every cell holds (difference about +0.2); a 0.2 higher error is reversed;
    under "higher is better" the two swap; equal rows are no effect for superiority at margin 0.05 and
    hold for non-inferiority; a 0.2 worsening with margin 0.05 reverses non-inferiority."""
    out = judge_one(claim(), rows)
    assert out["verdict"] == "holds" and out["difference"]["estimate"] == pytest.approx(0.2, abs=0.01)
    assert judge_one(claim(treatment="worse"), rows)["verdict"] == "reversed"
    assert judge_one(claim(better="higher"), rows)["verdict"] == "reversed"
    assert judge_one(claim(treatment="worse", better="higher"), rows)["verdict"] == "holds"
    assert judge_one(claim(treatment="same"), rows)["verdict"] == "no effect"
    assert judge_one(claim(treatment="same", kind="non-inferiority"), rows)["verdict"] == "holds"
    assert judge_one(claim(kind="non-inferiority"), rows)["verdict"] == "holds, better"
    assert judge_one(claim(treatment="worse", kind="non-inferiority"), rows)["verdict"] == "reversed"


def test_a_win_smaller_than_the_margin_says_so(rows):
    """The issue's case: a real improvement (every cell) smaller than the margin reads "holds, below
    margin", not "holds"; the same for a worsening."""
    assert judge_one(claim(margin=0.5), rows)["verdict"] == "holds, below margin"
    assert judge_one(claim(treatment="worse", margin=0.5), rows)["verdict"] == "reversed, below margin"


def test_one_cell_is_inconclusive_for_every_kind():
    """One cell: no interval and no test -> inconclusive, with null bounds and no sd (strict JSON)."""
    one = {"doc": [1.0], "doc+": [0.5]}
    for kind in ("superiority", "non-inferiority"):
        (out,) = judge_family(claim_tests([claim(kind=kind)], one), confirmatory=False)
        assert out["verdict"] == "inconclusive" and out["difference"]["low"] is None and out["sd"] is None
        json.dumps(out, allow_nan=False)


RECORD_KEYS = {"claim", "statement", "metric", "treatment", "baseline", "better", "kind", "margin", "where", "role", "difference",
               "interval_90", "p_value", "test", "p_adjusted", "adjustment", "family_size", "sd", "cells_needed", "confirmatory",
               "verdict"}


def family(rows) -> list[ClaimTest]:
    """Three primary claims (two superiority, one non-inferiority) and two secondary tests, on two
    scenes ('where'), with strata and an extra field on one."""
    primary = [claim(), claim(name="worse", treatment="worse"), claim(name="same", treatment="same", kind="non-inferiority")]
    tests = []
    for scene in ("street", "room"):
        sel = [i for i, s in enumerate(STRATA) if s == scene]
        sub = {k: v[sel] for k, v in rows.items()}
        tests += claim_tests(primary + [primary[0].on("ate", 0.1), primary[2].on("rre", 0.05)], sub, where=scene)
    tests.append(ClaimTest(primary[0], rows["doc+"], rows["doc"], STRATA, "both scenes", {"cells_used": 8}))
    return tests


@pytest.mark.parametrize("confirmatory", [True, False])
def test_judge_family_records_are_complete_strict_json(rows, confirmatory):
    """Every record has every documented field (and the test's extra ones), strict JSON, the claim's
    own fields, the oriented 95 % and 90 % intervals, and the confirmatory flag as given."""
    tests = family(rows)
    out = judge_family(tests, confirmatory=confirmatory)
    assert len(out) == len(tests)
    json.dumps(out, allow_nan=False)
    for t, r in zip(tests, out):
        assert set(r) == RECORD_KEYS | set(t.extra)
        c = t.claim
        assert (r["claim"], r["statement"], r["metric"], r["treatment"], r["baseline"], r["better"], r["kind"], r["margin"]) == (
            c.name, c.statement, c.metric, c.treatment, c.baseline, c.better, c.kind, c.margin)
        assert r["where"] == t.where and r["confirmatory"] is confirmatory and r["verdict"] in VERDICTS
        d = t.oriented()
        assert Interval.from_dict(r["difference"]) == t_interval(d, t.strata)
        assert Interval.from_dict(r["interval_90"]) == t_interval(d, t.strata, 0.90)
        assert r["sd"] == pytest.approx(float(np.std(d, ddof=1)))
    assert out[-1]["cells_used"] == 8


def test_judge_family_adjusts_primaries_by_holm_and_secondaries_by_bh(rows):
    """Holm runs over every primary test of the family (family_size = their number, 7 here, across
    scenes), BH over the secondary ones (4); each p_value is the claim's own test (exact sign-flip
    for superiority, the t test against -margin for non-inferiority); cells_needed plans at the
    Bonferroni level of the family for primaries; the verdict is verdict() of those adjusted values
    (the two one-sided tests adjusted the same way over the superiority tests)."""
    tests = family(rows)
    out = judge_family(tests, confirmatory=True)
    prim = [i for i, t in enumerate(tests) if t.claim.primary]
    sec = [i for i, t in enumerate(tests) if not t.claim.primary]
    assert (len(prim), len(sec)) == (7, 4)
    for i, t in enumerate(tests):
        d, c = t.oriented(), t.claim
        if c.kind == "superiority":
            assert out[i]["p_value"] == sign_flip_test(d) and out[i]["test"] == "exact sign-flip"
        else:
            assert out[i]["p_value"] == t_test(d, -c.margin, t.strata) and out[i]["test"] == "t test against -margin"
        role, adjustment, size = ("primary", "holm", 7) if c.primary else ("secondary", "bh", 4)
        assert (out[i]["role"], out[i]["adjustment"], out[i]["family_size"]) == (role, adjustment, size)
        level = ALPHA / 7 if c.primary else ALPHA
        assert out[i]["cells_needed"] == cells_needed(float(np.std(d, ddof=1)), c.margin, level)
    assert [out[i]["p_adjusted"] for i in prim] == holm([out[i]["p_value"] for i in prim]).tolist()
    assert [out[i]["p_adjusted"] for i in sec] == benjamini_hochberg([out[i]["p_value"] for i in sec]).tolist()
    for members, adjust in ((prim, holm), (sec, benjamini_hochberg)):
        sup = [i for i in members if tests[i].claim.kind == "superiority"]
        tost = dict(zip(sup, adjust([tost_p_value(tests[i].oriented(), tests[i].claim.margin, tests[i].strata) for i in sup])))
        for i in members:
            c = tests[i].claim
            expected = verdict(c.kind, c.margin, Interval.from_dict(out[i]["difference"]), out[i]["p_adjusted"], tost.get(i, 1.0))
            assert out[i]["verdict"] == expected


def test_a_bigger_family_makes_a_borderline_claim_inconclusive():
    """Holm's point: a claim that holds alone (sign-flip p = 2/256 at 8 cells, all cells better) is no
    longer significant among 10 primary tests of the family (adjusted p = 10 * 2/256 > 0.05)."""
    rng = np.random.default_rng(3)
    base = rng.normal(size=8)
    c = claim(margin=0.5)
    alone = judge_family([ClaimTest(c, base - 0.5, base)], confirmatory=True)[0]
    assert alone["verdict"] == "holds" and alone["p_value"] == 2 / 256
    noise = [ClaimTest(claim(name=f"n{i}", margin=0.5), rng.normal(size=8), rng.normal(size=8)) for i in range(9)]
    many = judge_family([ClaimTest(c, base - 0.5, base)] + noise, confirmatory=True)[0]
    assert many["family_size"] == 10 and many["p_adjusted"] == pytest.approx(10 * 2 / 256)
    assert many["verdict"] in ("inconclusive", "no effect")


def test_no_effect_is_the_90_percent_interval_inside_the_margin():
    """A single superiority claim that is not significant reads "no effect" exactly when its 90 %
    interval lies inside [-margin, margin] (the two one-sided t tests at 5 %), else "inconclusive"."""
    rng = np.random.default_rng(6)
    seen = set()
    for k in range(60):
        b = rng.normal(size=12)
        t = b + rng.normal(0.0, 0.05 + 0.01 * k, 12)
        (r,) = judge_family([ClaimTest(claim(margin=0.1, better="higher"), t, b)], confirmatory=True)
        if r["p_adjusted"] > ALPHA:
            inside = Interval.from_dict(r["interval_90"]).within(-0.1, 0.1)
            assert r["verdict"] == ("no effect" if inside else "inconclusive")
            seen.add(r["verdict"])
    assert seen == {"no effect", "inconclusive"}


def test_claim_tests_names_a_missing_row_and_the_rows_present(rows):
    """A claim about a row the study lacks: ValueError naming the claim, the row and the rows there are."""
    with pytest.raises(ValueError, match=r"claim 'doc-plus' needs row 'dso'; rows present: 'doc', 'doc\+', 'worse', 'same'"):
        claim_tests([claim(treatment="dso")], rows)


def test_claim_tests_carry_strata_and_where(rows):
    """claim_tests pairs each claim's two rows with the strata and 'where' given."""
    (t,) = claim_tests([claim()], rows, STRATA, where="street")
    assert t.where == "street" and list(t.strata) == STRATA and t.oriented() == pytest.approx(rows["doc"] - rows["doc+"])


# ------------------------------------------------------------------------ false verdicts by simulation


def test_vectorised_directional_verdicts_equal_judge_family():
    """The simulation's directional rule (stats_simulation.directional: Holm-adjusted exact sign-flip p
    and the t interval) marks exactly the records that judge_family gives "holds"/"reversed" (any
    variant), on 40 simulated families of 3 claims at 8 cells, some with true effects (at 8 cells a
    family of 10 can reject nothing, see the module docstring)."""
    rng = np.random.default_rng(12)
    x = rng.normal(size=(120, 8)) + rng.choice([0.0, 1.0, -1.5], 120)[:, None]
    fast = directional(x, family=3)
    for f in range(40):
        tests = [ClaimTest(claim(name=f"c{i}", better="higher", margin=1.0), x[3 * f + i], np.zeros(8)) for i in range(3)]
        slow = [r["verdict"].startswith(("holds", "reversed")) for r in judge_family(tests, confirmatory=True)]
        assert slow == fast[f].tolist()
    assert 0 < fast.sum() < fast.size


def test_vectorised_directional_verdicts_equal_judge_family_at_16_cells():
    """The same at 16 cells (65536 sign patterns) on 4 single claims, two of them directional."""
    rng = np.random.default_rng(13)
    x = rng.normal(size=(4, 16)) + np.array([0.0, 1.0, -1.0, 0.3])[:, None]
    fast = directional(x)[:, 0]
    slow = [judge_family([ClaimTest(claim(better="higher", margin=1.0), r, np.zeros(16))], confirmatory=True)[0]["verdict"] for r in x]
    assert [v.startswith(("holds", "reversed")) for v in slow] == fast.tolist()


@pytest.mark.parametrize("n", [8, 16])
@pytest.mark.parametrize("dist", ["normal", "t3"])
def test_one_null_claim_is_directional_at_most_6_percent(n, dist):
    """SIMULATIONS seeded single claims with no true effect (n cells, normal or t(3) differences): the
    verdict is "holds"/"reversed" (any variant) at most 6 % of the time (measured: 4.15 / 3.65 % at 8
    cells, 5.00 / 4.45 % at 16, normal / t(3))."""
    x = draw(np.random.default_rng(200 * n + len(dist)), dist, (SIMULATIONS, n))
    assert directional(x).mean() <= 0.06


@pytest.mark.parametrize("n", [8, 16])
@pytest.mark.parametrize("dist", ["normal", "t3"])
def test_a_family_of_ten_null_claims_is_directional_at_most_6_percent(n, dist):
    """SIMULATIONS seeded families of 10 claims with no true effect, Holm over the family: some claim
    of a family is directional at most 6 % of the time (measured: 0 % at 8 cells, where Holm cannot
    reject at all; 5.40 / 4.78 % at 16, normal / t(3); Bonferroni's bound 1 - 0.995^10 = 4.9 %)."""
    x = draw(np.random.default_rng(300 * n + len(dist)), dist, (SIMULATIONS * 10, n))
    assert directional(x, family=10).any(1).mean() <= 0.06


def test_the_old_rule_fails_the_false_verdict_check():
    """The check can fail: the old rule (holds iff the BCa interval's low > 0, reversed iff high < 0;
    old_rule.py) on 2000 seeded null claims of 8 normal cells is directional more than 6 % of the time
    (measured: 11.95 %; the issue measured 10-12 %)."""
    x = draw(np.random.default_rng(8 * 400 + 6), "normal", (2000, 8))
    verdicts = [old_verdict(*bootstrap_interval(r, resamples=1999, seed=i)) for i, r in enumerate(x)]
    assert np.mean([v in ("holds", "reversed") for v in verdicts]) > 0.06

