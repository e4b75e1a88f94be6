"""Verdicts of docvo.study.verdicts: every branch of the stated rule, the orientation of a
difference by the paper's direction, and judgements on synthetic rows whose truth is known."""

import json
import math

import numpy as np
import pytest

from docvo.study.intervals import Interval, paired_difference
from docvo.study.verdicts import RULE, VERDICTS, Claim, judge, oriented_difference, verdict


def iv(low: float, high: float) -> Interval:
    """An oriented difference with the given bounds (estimate at the midpoint)."""
    return Interval(estimate=(low + high) / 2, low=low, high=high, n=16, method="test")


NO_INTERVAL = Interval(estimate=0.3, low=math.nan, high=math.nan, n=1, method="bca bootstrap")


@pytest.mark.parametrize(
    "low, high, margin, expected",
    [
        (0.01, 0.5, 0.0, "holds"),  # excludes 0 on the good side
        (0.01, 0.5, 1.0, "holds"),  # holds wins over no effect, even inside the margin
        (-0.5, -0.01, 0.0, "reversed"),
        (-0.5, -0.01, 1.0, "reversed"),
        (-0.05, 0.05, 0.1, "no effect"),  # inside [-margin, margin], straddling 0
        (-0.1, 0.1, 0.1, "no effect"),  # the margin's ends count as inside
        (0.0, 0.0, 0.0, "no effect"),  # exactly no difference at all
        (-0.2, 0.05, 0.1, "inconclusive"),  # straddles 0, leaves the margin
        (-0.05, 0.3, 0.1, "inconclusive"),
        (-0.05, 0.05, 0.0, "inconclusive"),  # no margin: only an exact 0 is no effect
        (0.0, 0.3, 0.0, "inconclusive"),  # touching 0 does not exclude it
    ],
)
def test_improves_rule_every_branch(low, high, margin, expected):
    """'improves': low > 0 holds, high < 0 reversed, inside the margin no effect, else inconclusive."""
    assert verdict(iv(low, high), "improves", margin) == expected


@pytest.mark.parametrize(
    "low, high, margin, expected",
    [
        (-0.05, 0.05, 0.1, "holds"),
        (-0.1, 0.1, 0.1, "holds"),  # the margin's ends count as inside
        (0.01, 0.09, 0.1, "holds"),  # excluding 0 does not matter, only the margin does
        (0.11, 0.5, 0.1, "reversed"),  # entirely above the margin
        (-0.5, -0.11, 0.1, "reversed"),  # entirely below it
        (0.05, 0.2, 0.1, "inconclusive"),  # partly outside
        (-0.2, 0.2, 0.1, "inconclusive"),  # wider than the margin on both sides
        (0.1, 0.5, 0.1, "inconclusive"),  # touching the margin is not entirely outside
    ],
)
def test_equivalent_rule_every_branch(low, high, margin, expected):
    """'equivalent': inside [-margin, margin] holds, entirely outside reversed, else inconclusive."""
    assert verdict(iv(low, high), "equivalent", margin) == expected


@pytest.mark.parametrize("kind, margin", [("improves", 0.0), ("improves", 1.0), ("equivalent", 1.0)])
def test_no_interval_is_inconclusive(kind, margin):
    """Fewer than two paired values: no interval, whatever the estimate -> inconclusive."""
    assert verdict(NO_INTERVAL, kind, margin) == "inconclusive"


def test_verdicts_are_the_listed_ones_and_the_rule_is_stated():
    """VERDICTS lists the four outcomes and RULE (for reports) names each of them and the margin."""
    assert VERDICTS == ("holds", "reversed", "no effect", "inconclusive")
    for word in VERDICTS + ("margin", "low > 0", "high < 0"):
        assert word in RULE


@pytest.mark.parametrize(
    "kind, margin", [("improves", -0.1), ("improves", math.inf), ("improves", math.nan), ("equivalent", 0.0), ("better", 0.1)]
)
def test_verdict_rejects_bad_rules(kind, margin):
    """A negative or non-finite margin, an equivalence without margin or an unknown kind: ValueError."""
    with pytest.raises(ValueError):
        verdict(iv(0.1, 0.2), kind, margin)


def claim(**kw) -> Claim:
    fields = {
        "name": "doc-plus",
        "statement": "DOC+ lowers the RTE of DOC",
        "metric": "rte",
        "treatment": "doc+",
        "baseline": "doc",
        "better": "lower",
    } | kw
    return Claim(**fields)


@pytest.mark.parametrize(
    "kw",
    [
        {"better": "smaller"},
        {"kind": "same"},
        {"margin": -1.0},
        {"margin": math.nan},
        {"kind": "equivalent", "margin": 0.0},
        {"name": ""},
        {"metric": "  "},
        {"baseline": "doc+"},
    ],
)
def test_bad_claims_are_rejected(kw):
    """Unknown direction or kind, a negative / NaN margin, an equivalence without margin, empty
    names and a row compared with itself are refused."""
    with pytest.raises(ValueError):
        claim(**kw)


def test_orientation_follows_the_papers_direction():
    """Positive = treatment better: baseline - treatment when lower is better, treatment - baseline
    when higher is (same interval as paired_difference in that order)."""
    t, b = [1.0, 2.0, 3.5, 4.0], [2.0, 2.5, 4.0, 5.0]
    lower = oriented_difference(claim(better="lower"), t, b, resamples=999)
    higher = oriented_difference(claim(better="higher"), t, b, resamples=999)
    assert lower.estimate == pytest.approx(0.75) and higher.estimate == pytest.approx(-0.75)
    assert lower == paired_difference(b, t, resamples=999)
    assert higher == paired_difference(t, b, resamples=999)


def test_orientation_rejects_unequal_rows_naming_both_lengths():
    """Rows of different lengths cannot be paired; both lengths are named, in the claim's terms."""
    with pytest.raises(ValueError, match="treatment has 2, baseline has 3"):
        oriented_difference(claim(), [1.0, 2.0], [1.0, 2.0, 3.0])


SEEDS = 16


@pytest.fixture
def rows():
    """Per-seed values of four rows: a shared seed effect, plus an improvement (lower is better)
    of 0.2, a worsening of 0.2, and equality up to tiny noise."""
    rng = np.random.default_rng(42)
    seed_effect = rng.normal(1.0, 0.3, SEEDS)

    def noise() -> np.ndarray:
        return rng.normal(0.0, 0.01, SEEDS)

    return {
        "doc": seed_effect + noise(),
        "doc+": seed_effect - 0.2 + noise(),
        "worse": seed_effect + 0.2 + noise(),
        "same": seed_effect + noise(),
    }


def test_judge_a_clear_improvement_holds(rows):
    """A 0.2 lower error on every one of 16 seeds: the claim holds, difference about +0.2."""
    out = judge(claim(), rows)
    assert out["verdict"] == "holds" and out["difference"]["estimate"] == pytest.approx(0.2, abs=0.01)


def test_judge_a_clear_worsening_is_reversed(rows):
    """A 0.2 higher error on every seed: the improvement claim is reversed."""
    assert judge(claim(treatment="worse"), rows)["verdict"] == "reversed"


def test_judge_higher_is_better_flips_the_verdicts(rows):
    """The same rows under 'higher is better': the improvement becomes a reversal and back."""
    assert judge(claim(better="higher"), rows)["verdict"] == "reversed"
    assert judge(claim(treatment="worse", better="higher"), rows)["verdict"] == "holds"


def test_judge_equal_rows(rows):
    """Equal up to noise of 0.01: with a margin of 0.05, no effect for an improvement claim and
    holds for an equivalence claim; an equivalence claim on a 0.2 change is reversed."""
    assert judge(claim(treatment="same", margin=0.05), rows)["verdict"] == "no effect"
    assert judge(claim(treatment="same", kind="equivalent", margin=0.05), rows)["verdict"] == "holds"
    assert judge(claim(kind="equivalent", margin=0.05), rows)["verdict"] == "reversed"


def test_judge_one_seed_is_inconclusive():
    """One cell: no interval, so no verdict either way."""
    out = judge(claim(), {"doc": [1.0], "doc+": [0.5]})
    assert out["verdict"] == "inconclusive" and out["difference"]["low"] is None


def test_judge_record_is_complete_strict_json(rows):
    """The record has the claim's fields, the difference and the verdict, and is strict JSON."""
    c = claim(margin=0.05)
    out = judge(c, rows)
    assert set(out) == {
        "claim", "statement", "metric", "treatment", "baseline", "better", "kind", "margin", "difference", "verdict"
    }
    assert (out["claim"], out["statement"], out["metric"]) == (c.name, c.statement, c.metric)
    assert (out["treatment"], out["baseline"], out["better"], out["kind"], out["margin"]) == ("doc+", "doc", "lower", "improves", 0.05)
    assert Interval.from_dict(out["difference"]).to_dict() == out["difference"]
    json.dumps(out, allow_nan=False)


def test_judge_names_a_missing_row_and_the_rows_present(rows):
    """A claim about a row the study lacks: ValueError naming it and the rows there are."""
    with pytest.raises(ValueError, match=r"needs row 'dso'; rows present: 'doc', 'doc\+', 'worse', 'same'"):
        judge(claim(treatment="dso"), rows)
