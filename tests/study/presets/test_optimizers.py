"""The optimizers study (docvo.study.presets.optimizers): its rows, with pyramid depths capped at what
the image allows, and the equal-time rule: each second-order pyramid row is paired with the Adam row
of fewest iterations that took at least as long, and judged on success per cell by the verdict rule."""

import numpy as np

from docvo.correction.pyramid import max_pyramid_levels
from docvo.study.intervals import wilson_interval
from docvo.study.presets.optimizers.cell import OPTIMIZER_ROWS, configurations
from docvo.study.presets.optimizers.report import ADAM_ROWS, EQUAL_TIME_ROWS, equal_time, equal_time_markdown, equal_time_pairs

GN, LM = EQUAL_TIME_ROWS


def test_rows_cap_the_pyramid_at_what_the_image_allows_and_name_the_paired_rows():
    """Every row runs DOC; a 3-level row keeps its label but uses at most the levels the image fits;
    the equal-time and Adam rows of the report are rows of the cell."""
    small, large = (64, 24), (416, 128)
    assert max_pyramid_levels(24, 64) < 3 <= max_pyramid_levels(128, 416)
    rows = configurations(small)
    assert list(rows) == list(OPTIMIZER_ROWS) and {m for m, _ in rows.values()} == {"doc"}
    assert rows[GN][1].pyramid_levels == max_pyramid_levels(24, 64) and configurations(large)[GN][1].pyramid_levels == 3
    assert rows["Adam (paper)"][1].pyramid_levels == 1 and set(ADAM_ROWS + EQUAL_TIME_ROWS) <= set(rows)


def test_pairs_take_the_cheapest_adam_row_that_took_at_least_as_long():
    """The pairing reads wall times only: the first Adam row (fewest iterations) whose time is >= the
    row's, equal times included, and None when every Adam row was faster."""
    seconds = dict(zip(ADAM_ROWS, (1.0, 2.0, 3.0, 4.0)))
    assert equal_time_pairs({**seconds, GN: 2.0, LM: 3.5}) == {GN: ADAM_ROWS[1], LM: ADAM_ROWS[3]}
    assert equal_time_pairs({**seconds, GN: 0.5, LM: 4.5}) == {GN: ADAM_ROWS[0], LM: None}


def _summary(rates: dict[str, list[float]], trials: int = 100) -> dict:
    out = {}
    for label, per_cell in rates.items():
        n = int(round(sum(per_cell) * trials))
        out[label] = {"trials": trials * len(per_cell), "success_interval": wilson_interval(n, trials * len(per_cell)).to_dict(),
                      "success_rate_over_cells": wilson_interval(n, trials * len(per_cell)).to_dict(),
                      "cells": {f"street-seed{i}": {"success_rate": v} for i, v in enumerate(per_cell)}}
    return out


def test_verdicts_follow_the_paired_rule():
    """A row better than its paired Adam row in every cell by 10 points holds; one 10 points worse
    is reversed; the table names each pairing and every row's time per trial."""
    rng = np.random.default_rng(0)
    base = list(0.5 + 0.05 * rng.random(8))
    rates = {ADAM_ROWS[0]: [b - 0.2 for b in base], ADAM_ROWS[1]: base, ADAM_ROWS[2]: base, ADAM_ROWS[3]: base,
             GN: [b + 0.1 for b in base], LM: [b - 0.1 for b in base]}
    seconds = {ADAM_ROWS[0]: 1.0, ADAM_ROWS[1]: 2.0, ADAM_ROWS[2]: 3.0, ADAM_ROWS[3]: 4.0, GN: 1.5, LM: 2.5}
    doc = equal_time(_summary(rates), seconds)
    verdicts = {v["treatment"]: v for v in doc["verdicts"]}
    assert verdicts[GN]["baseline"] == ADAM_ROWS[1] and verdicts[GN]["verdict"] == "holds"
    assert verdicts[LM]["baseline"] == ADAM_ROWS[2] and verdicts[LM]["verdict"] == "reversed"
    assert doc["rows"][GN]["ms_per_trial"] == 1e3 * 1.5 / 800
    text = equal_time_markdown(doc)
    assert f"| {GN} | 1.9 | 1.50 |" in text and ADAM_ROWS[1] in text and "holds" in text
