"""The optimizers study (docvo.study.presets.optimizers): its rows, with pyramid depths capped at what
the image allows, and the equal-time rule: each row's time is its median over cells; per cell,
Adam's success interpolated at a second-order pyramid row's median time between the two Adam rows
whose median times bracket it, no usable cell where none do, both neighbouring Adam rows
reported, and every verdict in the preset's one family."""

import pytest

from docvo.correction.pyramid import max_pyramid_levels
from docvo.study.presets.optimizers.cell import OPTIMIZER_ROWS, configurations
from docvo.study.presets.optimizers.report import (
    ADAM_ROWS, CLAIMS, EQUAL_TIME_ROWS, MIN_USABLE_CELLS, equal_time, equal_time_markdown, equal_time_tests, interpolate_at,
)
from docvo.study.report import judge_claims

GN, LM = EQUAL_TIME_ROWS
A20, A40, A60, A80 = ADAM_ROWS


def test_rows_cap_the_pyramid_at_what_the_image_allows_and_name_the_paired_rows():
    """Every row runs DOC; a 3-level row keeps its label but uses at most the levels the image fits;
    the equal-time, Adam and claimed rows of the report are rows of the cell."""
    small, large = (64, 24), (416, 128)
    assert max_pyramid_levels(24, 64) < 3 <= max_pyramid_levels(128, 416)
    rows = configurations(small)
    assert list(rows) == list(OPTIMIZER_ROWS) and {m for m, _ in rows.values()} == {"doc"}
    assert rows[GN][1].pyramid_levels == max_pyramid_levels(24, 64) and configurations(large)[GN][1].pyramid_levels == 3
    assert rows["Adam (paper)"][1].pyramid_levels == 1 and set(ADAM_ROWS + EQUAL_TIME_ROWS) <= set(rows)
    assert all({c.treatment, c.baseline} <= set(rows) for c in CLAIMS)
    assert [c.kind for c in CLAIMS] == ["superiority", "superiority"] and {c.margin for c in CLAIMS} == {0.02}


def test_interpolation_between_the_bracketing_points():
    """Linear between the nearest time at or below and the nearest at or above (whatever their
    order), a point's own value at its exact time, and None outside the points' range."""
    assert interpolate_at(2.5, [1.0, 2.0, 3.0, 4.0], [0.2, 0.4, 0.6, 0.8]) == (pytest.approx(0.5), (1, 2))
    assert interpolate_at(2.5, [1.0, 3.0, 2.0, 4.0], [0.1, 0.3, 0.5, 0.7]) == (pytest.approx(0.4), (2, 1))
    assert interpolate_at(3.0, [1.0, 2.0, 3.0, 4.0], [0.2, 0.4, 0.6, 0.8]) == (0.6, (2, 2))
    assert interpolate_at(5.0, [1.0, 2.0, 3.0, 4.0], [0.2, 0.4, 0.6, 0.8]) is None
    assert interpolate_at(0.5, [1.0, 2.0], [0.2, 0.4]) is None


#: Four cells, hand-computed.  Adam's success per cell is 0.2 / 0.4 / 0.6 / 0.8 for 20-80 iterations
#: (cell 3: its 40- and 60-iteration times swapped, success 0.1 / 0.3 / 0.5 / 0.7).  Median Adam
#: times over the cells: 1, 2, 3, 4 s (the swapped cell is outvoted).
ADAM_SECONDS = [(1.0, 2.0, 3.0, 4.0)] * 3 + [(1.0, 3.0, 2.0, 4.0)]
ADAM_SUCCESS = [(0.2, 0.4, 0.6, 0.8)] * 3 + [(0.1, 0.3, 0.5, 0.7)]
#: GN: median 2.75 s (a 5 s load spike in cell 1 does not move it), 3/4 of the way from Adam 40 (2 s)
#: to Adam 60 (3 s): Adam at GN's time is 0.55 in cells 0-2 and 0.45 in cell 3.
GN_SECONDS, GN_SUCCESS = (2.5, 5.0, 3.0, 2.5), (0.9, 0.9, 0.8, 0.7)
#: LM: median 9 s, beyond every Adam row: no usable cell, no verdict.
LM_SECONDS, LM_SUCCESS = (9.0, 9.0, 9.0, 2.0), (0.5, 0.5, 0.5, 0.5)


def _campaign():
    keys = [f"street-seed{i}" for i in range(4)]
    rates = {a: [ADAM_SUCCESS[i][j] for i in range(4)] for j, a in enumerate(ADAM_ROWS)}
    rates.update({GN: list(GN_SUCCESS), LM: list(LM_SUCCESS), "Gauss-Newton": [0.3, 0.35, 0.4, 0.45]})
    seconds = {a: {k: ADAM_SECONDS[i][j] for i, k in enumerate(keys)} for j, a in enumerate(ADAM_ROWS)}
    seconds.update({GN: dict(zip(keys, GN_SECONDS)), LM: dict(zip(keys, LM_SECONDS)), "Gauss-Newton": dict.fromkeys(keys, 1.5)})
    summary = {label: {"trials": 400, "success_interval": {"estimate": sum(v) / 4, "low": 0.0, "high": 1.0, "n": 4, "confidence": 0.95, "method": "t"},
                       "cells": {k: {"scene": "street", "success_rate": x} for k, x in zip(keys, v)}} for label, v in rates.items()}
    return summary, seconds


def test_equal_time_interpolates_at_the_median_times_and_counts_unusable_cells():
    """GN's test is on every cell against Adam interpolated at GN's median time between the Adam
    rows' median times (0.55, 0.55, 0.55, 0.45 by hand), however one cell's times are disturbed;
    LM, beyond every Adam row, gives no test."""
    summary, seconds = _campaign()
    (test,) = equal_time_tests(summary, seconds)
    assert test.claim.treatment == GN and MIN_USABLE_CELLS == 2
    assert list(test.treatment_values) == [0.9, 0.9, 0.8, 0.7]
    assert list(test.baseline_values) == pytest.approx([0.55, 0.55, 0.55, 0.45])
    assert dict(test.extra) == {"usable_cells": 4, "cells": 4}
    doc = equal_time(summary, seconds, [])
    gn = doc["comparisons"][GN]
    assert [c["bracket"] for c in gn["cells"]] == [[A40, A60]] * 4
    assert gn["usable_cells"] == 4 and gn["difference"]["estimate"] == pytest.approx((0.35 + 0.35 + 0.25 + 0.25) / 4)
    assert doc["rows"][GN]["median_cell_seconds"] == pytest.approx(2.75)
    assert doc["comparisons"][LM]["usable_cells"] == 0 and doc["comparisons"][LM]["verdict"] is None


def test_both_neighbouring_adam_rows_by_median_time_with_their_time_ratios():
    """GN's median time (2.75 s) lies between Adam 40's (2 s) and Adam 60's (3 s); each neighbour
    carries GN's paired difference with it and the mean of the per-cell time ratios; the table
    names both and says which row has too few usable cells for a verdict."""
    summary, seconds = _campaign()
    gn = equal_time(summary, seconds, [])["comparisons"][GN]["neighbours"]
    assert gn["below"]["row"] == A40 and gn["above"]["row"] == A60
    ratios = [g / a for g, a in zip(GN_SECONDS, [s[1] for s in ADAM_SECONDS])]
    assert gn["below"]["time_ratio"]["estimate"] == pytest.approx(sum(ratios) / 4)
    assert gn["below"]["difference"]["estimate"] == pytest.approx(sum(g - a[1] for g, a in zip(GN_SUCCESS, ADAM_SUCCESS)) / 4)
    text = equal_time_markdown(equal_time(summary, seconds, []))
    assert f"| {GN} | 4 of 4 |" in text and A40 in text and A60 in text
    assert f"No verdict (fewer than 2 usable cells): {LM}." in text and "Equal time: A row's wall time is the median" in text


def test_equal_time_verdicts_share_the_family_of_the_presets_claims():
    """The per-iteration claims and the equal-time test are judged as one family (Holm over 3), and
    the equal-time table shows the family's verdict."""
    summary, seconds = _campaign()
    verdicts = judge_claims(summary, CLAIMS, equal_time_tests(summary, seconds))
    assert [v["claim"] for v in verdicts] == [c.name for c in CLAIMS] + [f"{GN} beats Adam at equal wall time"]
    assert {v["family_size"] for v in verdicts} == {3} and verdicts[-1]["usable_cells"] == 4
    doc = equal_time(summary, seconds, verdicts)
    assert doc["comparisons"][GN]["verdict"] == verdicts[-1]
    assert "(holm, 3)" in equal_time_markdown(doc)
