"""Markdown tables of study results (docvo.study.tables): GitHub tables with escaped pipes and rows of
the head's width, verdict rows oriented as the paper says, and the verdict lines ``docvo study`` prints."""

import pytest

from docvo.study.intervals import Interval
from docvo.study.tables import markdown_table, verdict_lines, verdict_rows

VERDICT = {"statement": "masks help", "claim": "masks", "metric": "success_rate", "treatment": "both", "baseline": "no mask",
           "difference": Interval(estimate=0.05, low=0.01, high=0.09, n=4, method="paired").to_dict(), "margin": 0.02,
           "verdict": "holds"}


def test_markdown_table_escapes_pipes_and_refuses_ragged_rows():
    """Head, a rule and one line per row; a ``|`` in a cell is escaped; a row of another width is refused."""
    assert markdown_table(["a", "b"], [["1", "x|y"]]) == "| a | b |\n| --- | --- |\n| 1 | x\\|y |\n"
    with pytest.raises(ValueError, match="a row has 1 cells, the head 2"):
        markdown_table(["a", "b"], [["1"]])


def test_verdict_rows_scale_the_difference_and_margin_and_name_the_metric():
    """A verdict row gives the statement, the metric's table name, the pair compared, the difference
    and margin times ``scale``, and the verdict in bold; no margin reads ``-``."""
    head, (row,) = verdict_rows([VERDICT], scale=100)
    assert len(head) == len(row) == 6
    assert row[:3] == ["masks help", "success (points)", "both vs no mask"] and row[4:] == ["2", "**holds**"]
    assert row[3] == Interval.from_dict(VERDICT["difference"]).format("+.3g", scale=100)
    assert verdict_rows([{**VERDICT, "margin": 0.0, "statement": ""}])[1][0][0::4] == ["masks", "-"]


def test_verdict_lines_are_one_per_verdict():
    """``verdict: CLAIM [METRIC]: VERDICT``, the claim's name standing in for an empty statement."""
    assert verdict_lines([VERDICT, {**VERDICT, "statement": ""}], indent="  ") == [
        "  verdict: masks help [success_rate]: holds", "  verdict: masks [success_rate]: holds"]
