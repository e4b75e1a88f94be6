"""``optimizers``: Adam (the paper; also with 40, 60 and 80 iterations), Gauss-Newton and
Levenberg-Marquardt (truncation and Huber IRLS weights), and each optimiser on a 3-level pyramid, on
the basin table; the summary's ``seconds`` give the wall time of each, ``error_vs_time.png`` the
mean error against wall time, and ``equal_time.md`` the second-order pyramid rows against Adam at
equal wall time (:func:`equal_time`)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, ROTATION_DEG, TRANSLATION_M, PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.data.atomic import write_bytes_atomic, write_json_atomic
from docvo.study.report import cell_values, percent_interval, timings, write_study
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, judge
from docvo.study.trials import with_methods, run_configurations, tag_cell
from docvo.viz.study_plots import plot_error_per_iteration

#: ``--method`` rows run beside the preset's own (:func:`docvo.study.trials.with_methods`).
TAKES_METHODS = True
DEFAULT_SCENES = ("street",)

#: The configurations: label -> DOCConfig changes.
OPTIMIZER_ROWS: dict[str, dict[str, Any]] = {
    "Adam (paper)": {},
    "Adam, 40 iterations": {"iterations": 40},
    "Adam, 60 iterations": {"iterations": 60},
    "Adam, 80 iterations": {"iterations": 80},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
    "Levenberg-Marquardt, Huber": {"optimizer": "levenberg-marquardt", "robust": "huber"},
    "Adam, 3 levels": {"pyramid_levels": 3},
    "Gauss-Newton, 3 levels": {"optimizer": "gauss-newton", "pyramid_levels": 3},
    "Levenberg-Marquardt, 3 levels": {"optimizer": "levenberg-marquardt", "pyramid_levels": 3},
}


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


def configurations(size: tuple[int, int]) -> dict[str, tuple[str, DOCConfig]]:
    """The rows at image ``size`` (W, H).  Pyramid rows keep their label; on images too small for 3
    levels they use the most that fit (the summary's config records the levels used)."""
    fit = max_pyramid_levels(size[1], size[0])
    configs = {}
    for label, changes in OPTIMIZER_ROWS.items():
        ch = {**changes, "pyramid_levels": min(changes.get("pyramid_levels", 1), fit)}
        configs[label] = ("doc", replace(DOCConfig(), **ch))
    return configs


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every optimiser row on the cell's pairs and the full basin table."""
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i) for i in scene.pair_frames]
    table = make_table(ROTATION_DEG, TRANSLATION_M, COMBINED, trials=s.trials, seed=scene.seed)
    records = run_configurations(pairs, table, with_methods(configurations(scene.size), s.methods), False)
    return {"records": tag_cell(records, scene.scene, scene.seed)}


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
