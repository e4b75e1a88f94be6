"""Markdown tables of study results (docvo.study.tables): GitHub tables with escaped pipes and rows of
the head's width, verdict rows (claim, where, metric and role, the pair, the oriented difference with
its interval, margin, adjusted p with its method and family size, verdict; exploratory verdicts
marked), and the verdict lines ``docvo study`` prints."""

import pytest

from docvo.study.intervals import Interval
from docvo.study.tables import markdown_table, verdict_lines, verdict_rows
from docvo.study.verdicts import Claim, claim_tests, judge_family

DIFFERENCE = Interval(estimate=0.05, low=0.01, high=0.09, n=16, method="stratified t")
VERDICT = {"statement": "masks help", "claim": "masks", "metric": "success_rate", "treatment": "both", "baseline": "no mask",
           "difference": DIFFERENCE.to_dict(), "margin": 0.02, "where": "street", "role": "primary", "p_adjusted": 0.0123,
           "adjustment": "holm", "family_size": 6, "confirmatory": True, "verdict": "holds"}

HEAD = ["claim (paper)", "where", "metric (role)", "treatment vs baseline", "difference, positive = as the paper says (95 %)",
        "margin", "p (adjusted)", "verdict"]


def test_markdown_table_escapes_pipes_and_refuses_ragged_rows():
    """Head, a rule and one line per row; a ``|`` in a cell is escaped; a row of another width is refused."""
    assert markdown_table(["a", "b"], [["1", "x|y"]]) == "| a | b |\n| --- | --- |\n| 1 | x\\|y |\n"
    with pytest.raises(ValueError, match="a row has 1 cells, the head 2"):
        markdown_table(["a", "b"], [["1"]])


def test_verdict_rows_give_every_column_scaled():
    """A confirmatory verdict row: the statement, where, the metric's table name with its role, the
    pair compared, the difference and its interval times ``scale`` with ``unit``, the margin times
    ``scale``, the adjusted p with its method and family size, and the verdict in bold."""
    head, (row,) = verdict_rows([VERDICT], scale=100, unit=" points")
    assert head == HEAD and len(row) == len(head)
    assert row == ["masks help", "street", "success (points) (primary)", "both vs no mask",
                   DIFFERENCE.format("+.3g", scale=100, unit=" points"), "2", "0.012 (holm, 6)", "**holds**"]
    assert row[4] == "+5 points [+1, +9]"


def test_exploratory_verdicts_are_marked_and_not_bold():
    """A verdict on seeds below the confirmatory range reads "VERDICT (exploratory)", never in bold."""
    _, (row,) = verdict_rows([{**VERDICT, "confirmatory": False, "verdict": "holds, below margin"}])
    assert row[-1] == "holds, below margin (exploratory)"


def test_verdict_rows_fall_back_and_take_per_record_scales():
    """An empty statement shows the claim's name, an empty 'where' a dash, an unknown metric its own
    name, a secondary role says so; a tiny p reads "< 1e-4"; a record's own ``scale`` and ``unit``
    win over the table's (tables mixing metrics)."""
    v = {**VERDICT, "statement": "", "where": "", "metric": "ssim", "role": "secondary", "p_adjusted": 3e-7, "adjustment": "bh",
         "family_size": 2, "scale": 1000.0, "unit": " mm"}
    _, (row,) = verdict_rows([v], scale=100, unit=" points")
    assert row[:3] == ["masks", "-", "ssim (secondary)"]
    assert row[4] == DIFFERENCE.format("+.3g", scale=1000.0, unit=" mm") and row[5] == "20"
    assert row[6] == "< 1e-4 (bh, 2)"


def test_verdict_rows_without_an_interval_say_so():
    """A one-cell difference (null bounds) is written "(n=1, no interval)"."""
    one = Interval(estimate=0.25, low=float("nan"), high=float("nan"), n=1, method="t").to_dict()
    _, (row,) = verdict_rows([{**VERDICT, "difference": one, "verdict": "inconclusive"}], scale=100)
    assert row[4] == "+25 (n=1, no interval)"


def test_verdict_rows_take_judge_family_records():
    """The records judge_family writes are what verdict_rows reads: one row per record, in order."""
    c = Claim("b helps", "B helps", "success_rate", "B", "A", "higher", margin=0.02)
    values = {"A": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], "B": [0.35, 0.4, 0.6, 0.6, 0.8, 0.85]}
    records = judge_family(claim_tests([c, c.on("success_rate", 0.05)], values), confirmatory=False)
    head, rows = verdict_rows(records, scale=100)
    assert len(rows) == 2 and all(len(r) == len(head) for r in rows)
    assert rows[0][2] == "success (points) (primary)" and rows[1][2] == "success (points) (secondary)"
    assert rows[0][6].endswith("(holm, 1)") and rows[1][6].endswith("(bh, 1)") and rows[0][7].endswith("(exploratory)")


def test_verdict_lines_are_one_per_verdict():
    """``verdict: CLAIM [METRIC, ROLE, WHERE]: VERDICT (p adj P)``, the claim's name standing in for an
    empty statement, no WHERE when empty, exploratory verdicts marked."""
    lines = verdict_lines([VERDICT, {**VERDICT, "statement": "", "where": "", "confirmatory": False}], indent="  ")
    assert lines == [
        "  verdict: masks help [success_rate, primary, street]: holds (p adj 0.012)",
        "  verdict: masks [success_rate, primary]: holds (p adj 0.012) (exploratory: seeds below the confirmatory range)",
    ]
