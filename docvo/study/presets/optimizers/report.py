"""The ``optimizers`` report: the study of every optimiser row, ``error_vs_time.png`` and the
second-order pyramid rows against Adam at equal wall time (``equal_time.{json,md}``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from docvo.data.atomic import write_bytes_atomic, write_json_atomic
from docvo.study.report import cell_values, percent_interval, study_lines, timings, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, judge
from docvo.viz.study_plots import plot_error_per_iteration

#: The Adam rows, fewest iterations first, and the second-order rows compared with them at equal
#: wall time (:func:`equal_time`).
ADAM_ROWS = ("Adam (paper)", "Adam, 40 iterations", "Adam, 60 iterations", "Adam, 80 iterations")
EQUAL_TIME_ROWS = ("Gauss-Newton, 3 levels", "Levenberg-Marquardt, 3 levels")
#: A success-rate difference below this (2 points) does not count as a win per second.
EQUAL_TIME_MARGIN = 0.02

EQUAL_TIME_RULE = (
    "Each second-order row is paired with the Adam row of fewest iterations whose wall time, summed "
    "over the study's cells, is at least the second-order row's: Adam gets at least as much time. "
    "The pairing is chosen by wall time alone, never by success, so it is taken on the reported "
    "cells themselves. The second-order row beats Adam per second when the verdict on 'it improves "
    f"on that Adam row' (success rate per cell, margin {100 * EQUAL_TIME_MARGIN:g} points) holds. "
    "Where no Adam row takes that long, there is no pairing and no verdict."
)


def paired_adam_rows(seconds: dict[str, float], rows: tuple[str, ...], adam_rows: tuple[str, ...]) -> dict[str, str | None]:
    """The equal-time pairing: for each of ``rows`` in ``seconds`` (row -> wall time), the first of
    ``adam_rows`` (fewest iterations first) that took at least as long, or ``None``."""
    return {row: next((a for a in adam_rows if a in seconds and seconds[a] >= seconds[row]), None) for row in rows if row in seconds}


def equal_time_pairs(seconds: dict[str, float]) -> dict[str, str | None]:
    """:func:`paired_adam_rows` of :data:`EQUAL_TIME_ROWS` with :data:`ADAM_ROWS`."""
    return paired_adam_rows(seconds, EQUAL_TIME_ROWS, ADAM_ROWS)


def equal_time(summary: dict[str, Any], seconds: dict[str, float]) -> dict[str, Any]:
    """The second-order rows against Adam at equal wall time, by :data:`EQUAL_TIME_RULE`: the
    pairing, each row's wall time and time per trial, and the verdict on each pairing
    (:func:`docvo.study.verdicts.judge`)."""
    values = cell_values(summary)
    trials = {label: c["trials"] for label, c in summary.items()}
    verdicts = []
    for row, adam in equal_time_pairs(seconds).items():
        if adam is None:
            continue
        claim = Claim(name=f"{row} beats Adam per second", statement=f"{row} beats Adam at equal wall time",
                      metric="success_rate", treatment=row, baseline=adam, better="higher", margin=EQUAL_TIME_MARGIN)
        verdicts.append(judge(claim, values))
    rows = {label: {"seconds": seconds[label], "ms_per_trial": 1e3 * seconds[label] / trials[label],
                    "success_interval": summary[label]["success_interval"],
                    "success_rate_over_cells": summary[label]["success_rate_over_cells"]}
            for label in (*ADAM_ROWS, *EQUAL_TIME_ROWS) if label in seconds}
    return {"rule": EQUAL_TIME_RULE, "pairs": equal_time_pairs(seconds), "rows": rows, "verdicts": verdicts}


def equal_time_markdown(doc: dict[str, Any]) -> str:
    """The equal-time table (each row's time per trial and success) and the verdicts, as Markdown."""
    head = ["configuration", "wall time per trial (ms)", "x Adam (paper)", "success (Wilson 95 %)", "mean over cells (bootstrap 95 %)", "paired with"]
    base = doc["rows"][ADAM_ROWS[0]]["ms_per_trial"] if ADAM_ROWS[0] in doc["rows"] else np.nan
    rows = [[label, f"{r['ms_per_trial']:.1f}", f"{r['ms_per_trial'] / base:.2f}", percent_interval(r["success_interval"]),
             percent_interval(r["success_rate_over_cells"]), doc["pairs"].get(label) or ("-" if label in ADAM_ROWS else "no Adam row took as long")]
            for label, r in doc["rows"].items()]
    text = "optimizers at equal wall time\n\n" + markdown_table(head, rows)
    if doc["verdicts"]:
        text += "\n" + markdown_table(*verdict_rows(doc["verdicts"], scale=100, unit=" points"))
    return text + f"\nPairing: {doc['rule']}\n\nVerdicts: {RULE}\n"


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the optimiser study, ``error_vs_time.png`` (from ``timings.json``) and the equal-time
    comparison (``equal_time.{json,md}``) into ``out``."""
    records = [r for _, c in done for r in c["records"]]
    doc = write_study(out, records, s.criterion, {"preset": "optimizers", "settings": settings_record(s)},
                      title="optimizers: success over the basin table")
    seconds = timings(records)
    timed = {label: {**c, "seconds": seconds[label]["seconds"]} for label, c in doc["configurations"].items()}
    plot_error_per_iteration(timed, out / "error_vs_time.png", against="time")
    eq = equal_time(doc["configurations"], {label: t["seconds"] for label, t in seconds.items()})
    write_json_atomic(out / "equal_time.json", eq)
    write_bytes_atomic(out / "equal_time.md", equal_time_markdown(eq).encode())
    return {**doc, "equal_time": eq}


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every row's pooled success (the equal-time table is in ``equal_time.md``)."""
    return study_lines(doc)
