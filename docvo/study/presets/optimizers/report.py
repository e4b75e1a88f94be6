"""The ``optimizers`` report: the study of every optimiser row with the verdicts on its claims,
``error_vs_time.png``, and the second-order pyramid rows against Adam at equal wall time
(``equal_time.{json,md}``, by :data:`EQUAL_TIME_RULE`).  Every verdict of the preset, per iteration
and at equal time, is judged in one family."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from docvo.data.atomic import write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval, paired_difference, t_interval
from docvo.study.report import cell_strata, cell_values, percent_interval, study_lines, summarise, timings, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.trials import TrialRecord
from docvo.study.verdicts import RULE, Claim, ClaimTest
from docvo.viz.study_plots import plot_error_per_iteration

#: The Adam rows (20, 40, 60 and 80 iterations) that the equal-time comparison interpolates between,
#: and the second-order rows it compares with them.
ADAM_ROWS = ("Adam (paper)", "Adam, 40 iterations", "Adam, 60 iterations", "Adam, 80 iterations")
EQUAL_TIME_ROWS = ("Gauss-Newton, 3 levels", "Levenberg-Marquardt, 3 levels")

#: The smallest difference in success per cell that counts (2 points), for every claim of the
#: preset; declared before the confirmatory run, never taken from the data.
MARGIN = 0.02

#: The claims on the basin table, declared before the confirmatory run (success rate per cell).
CLAIMS = (
    Claim(name="Gauss-Newton beats Adam per iteration", statement="Gauss-Newton beats Adam per iteration (20 each, one level)",
          metric="success_rate", treatment="Gauss-Newton", baseline="Adam (paper)", better="higher", margin=MARGIN),
    Claim(name="the pyramid widens the second-order basin", statement="3 pyramid levels widen Gauss-Newton's basin",
          metric="success_rate", treatment="Gauss-Newton, 3 levels", baseline="Gauss-Newton", better="higher", margin=MARGIN),
)

#: The baseline of an equal-time claim: Adam interpolated, cell by cell, at the row's own time.
ADAM_AT_EQUAL_TIME = "Adam at equal wall time (interpolated per cell)"

#: The claims at equal wall time, one per second-order pyramid row.
EQUAL_TIME_CLAIMS = tuple(
    Claim(name=f"{row} beats Adam at equal wall time", statement=f"{row} beats Adam at equal wall time", metric="success_rate",
          treatment=row, baseline=ADAM_AT_EQUAL_TIME, better="higher", margin=MARGIN)
    for row in EQUAL_TIME_ROWS
)

#: The fewest usable cells an equal-time claim is judged on.
MIN_USABLE_CELLS = 2

EQUAL_TIME_RULE = (
    "A row's wall time is the median over the study's cells of its time in each cell (summed over the "
    "cell's problems): a property of the code on this host, measured once per cell, and the median keeps "
    "a load spike on one cell's row (a shared machine) out of it. In each cell, Adam's success rate at a "
    "second-order row's median time is interpolated linearly between the two Adam rows (20, 40, 60 and 80 "
    "iterations) whose median times bracket it (an Adam row of exactly that time gives its own rate); "
    "where no two Adam rows bracket it, no cell is usable and there is no verdict. 'X beats Adam at "
    "equal wall time' is judged on X's per-cell success rate against the interpolated Adam's, paired "
    f"over the cells (margin {100 * MARGIN:g} points), in one family with the preset's other claims. "
    "Beside it, descriptive: the two Adam rows that neighbour X by median time, X's paired difference "
    "with each, and the time ratio X / that row with its t interval over cells (of the per-cell ratios)."
)


def cell_seconds(records: Sequence[TrialRecord]) -> dict[str, dict[str, float]]:
    """``label -> {cell key -> wall time}``: each row's seconds summed over its records in each cell."""
    out: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    for r in records:
        out[r.label][r.cell] += r.seconds
    return {label: dict(cells) for label, cells in out.items()}


def interpolate_at(t: float, times: Sequence[float], values: Sequence[float]) -> tuple[float, tuple[int, int]] | None:
    """The value at time ``t`` linearly interpolated between the two points of ``(times, values)``
    that bracket it (the nearest time at or below ``t`` and the nearest at or above), with the
    indices of those two points; ``None`` when no point lies on one side.  A point exactly at ``t``
    gives its own value (both indices its own).

    >>> value, points = interpolate_at(1.5, [1.0, 2.0, 4.0], [0.2, 0.4, 0.9])
    >>> round(value, 6), points
    (0.3, (0, 1))
    """
    ts = np.asarray(times, float)
    below, above = np.flatnonzero(ts <= t), np.flatnonzero(ts >= t)
    if not below.size or not above.size:
        return None
    lo = int(below[np.argmax(ts[below])])
    hi = int(above[np.argmin(ts[above])])
    if ts[lo] == ts[hi]:
        return float(values[lo]), (lo, lo)
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return float((1 - w) * values[lo] + w * values[hi]), (lo, hi)


def median_seconds(seconds: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    """``label -> the median over cells of its wall time in each cell``."""
    return {label: float(np.median(list(cells.values()))) for label, cells in seconds.items()}


def _adam_at(summary: dict[str, Any], seconds: Mapping[str, Mapping[str, float]], row: str) -> list[dict[str, Any]]:
    """Per cell (in :func:`docvo.study.report.cell_values`' order): ``row``'s time there, and Adam's
    success interpolated at ``row``'s median time between the two Adam rows whose median times
    bracket it, with those rows (``None`` when no two Adam rows bracket it)."""
    values = cell_values(summary)
    adam = [a for a in ADAM_ROWS if a in values]
    median = median_seconds(seconds)
    out = []
    for i, key in enumerate(summary[row]["cells"]):
        found = interpolate_at(median[row], [median[a] for a in adam], [values[a][i] for a in adam])
        out.append({"cell": key, "seconds": seconds[row][key], "adam_seconds": {a: seconds[a][key] for a in adam},
                    "adam_success": None if found is None else found[0],
                    "bracket": None if found is None else [adam[found[1][0]], adam[found[1][1]]]})
    return out


def equal_time_tests(summary: dict[str, Any], seconds: Mapping[str, Mapping[str, float]]) -> list[ClaimTest]:
    """The evidence of :data:`EQUAL_TIME_CLAIMS` (rows present only): each row's per-cell success
    against the interpolated Adam's over the usable cells, with ``usable_cells`` and ``cells`` in
    its ``extra``; a row with fewer than :data:`MIN_USABLE_CELLS` usable cells gives no test."""
    values, strata = cell_values(summary), cell_strata(summary)
    tests = []
    for claim in EQUAL_TIME_CLAIMS:
        if claim.treatment not in values:
            continue
        per_cell = _adam_at(summary, seconds, claim.treatment)
        usable = [i for i, c in enumerate(per_cell) if c["adam_success"] is not None]
        if len(usable) < MIN_USABLE_CELLS:
            continue
        tests.append(ClaimTest(claim, [values[claim.treatment][i] for i in usable], [per_cell[i]["adam_success"] for i in usable],
                               [strata[i] for i in usable], where="equal wall time",
                               extra={"usable_cells": len(usable), "cells": len(per_cell)}))
    return tests


def _neighbour(summary: dict[str, Any], seconds: Mapping[str, Mapping[str, float]], row: str, adam: str | None) -> dict[str, Any] | None:
    if adam is None:
        return None
    values, strata = cell_values(summary), cell_strata(summary)
    keys = list(summary[row]["cells"])
    ratios = [seconds[row][k] / seconds[adam][k] for k in keys]
    return {"row": adam, "seconds": sum(seconds[adam].values()),
            "difference": paired_difference(values[row], values[adam], strata).to_dict(),
            "time_ratio": t_interval(ratios, strata).to_dict()}


def equal_time(summary: dict[str, Any], seconds: Mapping[str, Mapping[str, float]], verdicts: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The second-order pyramid rows against Adam at equal wall time, by :data:`EQUAL_TIME_RULE`:
    every Adam and second-order row's time and success; per second-order row its cells (time,
    interpolated Adam, the bracketing rows), the usable count, the paired difference over them, both
    neighbouring Adam rows by total time (descriptive) and its verdict from ``verdicts`` (the
    preset's family; ``None`` with too few usable cells)."""
    strata = cell_strata(summary)
    values = cell_values(summary)
    totals = {label: sum(cells.values()) for label, cells in seconds.items()}
    median = median_seconds(seconds)
    rows = {label: {"seconds": totals[label], "median_cell_seconds": median[label],
                    "ms_per_trial": 1e3 * totals[label] / summary[label]["trials"],
                    "success_interval": summary[label]["success_interval"]}
            for label in (*ADAM_ROWS, *EQUAL_TIME_ROWS) if label in summary}
    by_claim = {v["claim"]: v for v in verdicts}
    adam = sorted((a for a in ADAM_ROWS if a in median), key=lambda a: median[a])
    comparisons = {}
    for claim in EQUAL_TIME_CLAIMS:
        row = claim.treatment
        if row not in summary:
            continue
        per_cell = _adam_at(summary, seconds, row)
        usable = [i for i, c in enumerate(per_cell) if c["adam_success"] is not None]
        below = next((a for a in reversed(adam) if median[a] <= median[row]), None)
        above = next((a for a in adam if median[a] >= median[row]), None)
        difference = (paired_difference([values[row][i] for i in usable], [per_cell[i]["adam_success"] for i in usable],
                                        [strata[i] for i in usable]).to_dict() if usable else None)
        comparisons[row] = {"cells": per_cell, "usable_cells": len(usable),
                            "difference": difference,
                            "neighbours": {"below": _neighbour(summary, seconds, row, below), "above": _neighbour(summary, seconds, row, above)},
                            "verdict": by_claim.get(claim.name)}
    return {"rule": EQUAL_TIME_RULE, "rows": rows, "comparisons": comparisons}


def _neighbour_text(n: dict[str, Any] | None) -> str:
    if n is None:
        return "none"
    ratio = Interval.from_dict(n["time_ratio"]).format(".2f")
    return f"{n['row']}: {percent_interval(n['difference'], signed=True)} points, time ratio {ratio}"


def equal_time_markdown(doc: dict[str, Any]) -> str:
    """The equal-time tables (each row's time per trial and success; each second-order row against
    interpolated Adam and against both neighbouring Adam rows) and the verdicts, with both rules,
    as Markdown."""
    base = doc["rows"][ADAM_ROWS[0]]["ms_per_trial"] if ADAM_ROWS[0] in doc["rows"] else float("nan")
    head = ["configuration", "wall time per trial (ms)", "x Adam (paper)", "success, mean over cells (95 % t)"]
    rows = [[label, f"{r['ms_per_trial']:.1f}", f"{r['ms_per_trial'] / base:.2f}", percent_interval(r["success_interval"])]
            for label, r in doc["rows"].items()]
    text = "optimizers at equal wall time\n\n" + markdown_table(head, rows)
    head = ["configuration", "usable cells", "minus Adam interpolated at its time (points, 95 % t)",
            "neighbour below (less median time): difference, time ratio (95 % t)", "neighbour above (more median time): difference, time ratio (95 % t)"]
    rows = [[row, f"{c['usable_cells']} of {len(c['cells'])}", "-" if c["difference"] is None else percent_interval(c["difference"], signed=True),
             _neighbour_text(c["neighbours"]["below"]), _neighbour_text(c["neighbours"]["above"])]
            for row, c in doc["comparisons"].items()]
    text += "\n" + markdown_table(head, rows)
    verdicts = [c["verdict"] for c in doc["comparisons"].values() if c["verdict"] is not None]
    if verdicts:
        text += "\n" + markdown_table(*verdict_rows(verdicts, scale=100, unit=" points"))
    missing = [row for row, c in doc["comparisons"].items() if c["usable_cells"] < MIN_USABLE_CELLS]
    if missing:
        text += f"\nNo verdict (fewer than {MIN_USABLE_CELLS} usable cells): {', '.join(missing)}.\n"
    return text + f"\nEqual time: {doc['rule']}\n\nVerdicts: {RULE}\n"


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the optimiser study with the verdicts of :data:`CLAIMS` and the equal-time claims (one
    family), ``error_vs_time.png`` (from the wall times) and the equal-time comparison
    (``equal_time.{json,md}``) into ``out``."""
    records = [r for _, c in done for r in c["records"]]
    seconds = cell_seconds(records)
    tests = equal_time_tests(summarise(records, s.criterion), seconds)
    doc = write_study(out, records, s.criterion, {"preset": "optimizers", "settings": settings_record(s)}, CLAIMS,
                      title="optimizers: success over the basin table", tests=tests)
    totals = timings(records)
    timed = {label: {**c, "seconds": totals[label]["seconds"]} for label, c in doc["configurations"].items()}
    plot_error_per_iteration(timed, out / "error_vs_time.png", against="time")
    eq = equal_time(doc["configurations"], seconds, doc["verdicts"])
    write_json_atomic(out / "equal_time.json", eq)
    write_bytes_atomic(out / "equal_time.md", equal_time_markdown(eq).encode())
    return {**doc, "equal_time": eq}


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's success over cells and every verdict of the family
    (the equal-time tables are in ``equal_time.md``)."""
    return study_lines(doc)
