"""Whole-sequence reports (docvo.study.sequence_report): rows as means over cells with t
intervals, differences paired by cell (lower is better), cells with the same rows, and the lines
``docvo study`` prints per scene."""

import pytest

from docvo.study.intervals import Interval, paired_difference, t_interval
from docvo.study.sequence_report import compare_rows, per_scene_lines, summarise_sequences


def sequence_rows(rte_a, rte_b):
    return {"A": {"rte_percent": rte_a, "rre_deg_per_100m": 3.0, "ate": {"rmse": 0.05}},
            "B": {"rte_percent": rte_b, "rre_deg_per_100m": 3.0, "ate": {"rmse": 0.05}}}


def test_sequence_rows_are_means_over_cells_and_differences_are_paired_lower_is_better():
    """A row's metric is the mean over cells with a t interval; B - A is paired by cell and
    oriented so that positive = B lower (better)."""
    cells = [(f"street-seed{i}", sequence_rows(1.0 + 0.3 * i, 0.9 + 0.3 * i)) for i in range(5)]
    summary = summarise_sequences(cells)
    a = [1.0 + 0.3 * i for i in range(5)]
    assert Interval.from_dict(summary["A"]["metrics"]["rte_percent"]) == t_interval(a)
    rte = next(c for c in compare_rows(summary, [("B", "A")]) if c["metric"] == "rte_percent")
    assert Interval.from_dict(rte["difference"]) == paired_difference(a, [0.9 + 0.3 * i for i in range(5)])
    assert rte["difference"]["estimate"] == pytest.approx(0.1) and rte["difference"]["low"] > 0


def test_sequence_cells_must_have_the_same_rows():
    with pytest.raises(ValueError, match="cell street-seed1 has rows"):
        summarise_sequences([("street-seed0", sequence_rows(1, 1)), ("street-seed1", {"A": sequence_rows(1, 1)["A"]})])


def test_per_scene_lines_give_each_row_s_rte_and_ate_then_the_verdicts():
    iv = lambda e, lo, hi: Interval(estimate=e, low=lo, high=hi, n=2, method="t").to_dict()  # noqa: E731
    per_scene = {"street": {"cells": ["street-seed0", "street-seed1"],
                            "rows": {"(f) DOC": {"metrics": {"rte_percent": iv(1.54, 1.43, 1.64), "ate_rmse_m": iv(0.0194, 0.0148, 0.024)}}},
                            "verdicts": [{"statement": "three frames (DOC+) beat two (DOC)", "claim": "x", "metric": "ate_rmse_m",
                                          "verdict": "inconclusive", "where": "street", "role": "secondary", "p_adjusted": 0.5,
                                          "confirmatory": True}]}}
    assert per_scene_lines(per_scene) == [
        "street: mean over 2 cells (95 % t):",
        "  (f) DOC                                      RTE 1.54 % [1.43, 1.64]  ATE 0.0194 m [0.0148, 0.024]",
        "  verdict: three frames (DOC+) beat two (DOC) [ate_rmse_m, secondary, street]: inconclusive (p adj 0.5)",
    ]
