"""The ``equal-time-sequence`` report: per scene, every row's means with intervals, its wall time
per frame, the equal-time pairing and verdicts (``equal_time_sequence.{json,csv,md,png}``)."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval, t_interval
from docvo.study.presets.equal_time_sequence.cell import ROWS, row_label
from docvo.study.presets.optimizers.report import paired_adam_rows
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE
from docvo.study.sequence_report import cell_values, per_scene_lines, summarise_sequences
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, ClaimTest
from docvo.viz.study_plots import plot_accuracy_against_time

#: Adam with 100 iterations is there to take at least as long as the second-order rows at batch 1
#: (with 60 it was faster than Gauss-Newton on 3 levels in every scene and noise at 1abd1d2).
ADAM_ROWS = ("Adam (paper)", "Adam, 60 iterations", "Adam, 100 iterations")
SECOND_ORDER_ROWS = ("Gauss-Newton, 3 levels", "Levenberg-Marquardt, 3 levels")
#: Metrics judged (lower is better) and the margin of each verdict: this share of the paired Adam
#: row's mean (a smaller difference does not count).
METRICS = ("rte_percent", "ate_rmse_m")
MARGIN_SHARE = 0.05

RULE_TEXT = (
    "Each second-order row is paired, per scene and noise, with the Adam row of fewest iterations "
    "whose mean wall time per frame (over the scene's cells) is at least the second-order row's, so "
    "Adam gets at least as much time; the pairing reads wall times alone. The second-order row "
    f"beats Adam per second on a metric when the verdict on 'it improves on that Adam row' (margin "
    f"{100 * MARGIN_SHARE:g} % of the Adam row's mean) holds. Where no Adam row took that long there is no verdict."
)


def equal_time_verdicts(summary: dict[str, Any], noise: str) -> tuple[dict[str, str | None], list[dict[str, Any]]]:
    """The pairing of each second-order row of ``noise`` with an Adam row (by mean wall time per
    frame) and the verdicts of :data:`RULE_TEXT` on :data:`METRICS`."""
    t = {row: summary[row_label(noise, row)]["seconds_per_frame"]["estimate"] for row in ROWS}
    pairs = paired_adam_rows(t, SECOND_ORDER_ROWS, ADAM_ROWS)
    values = {m: cell_values(summary, m) for m in METRICS}
    verdicts = []
    for row, adam in pairs.items():
        if adam is None:
            continue
        for m in METRICS:
            margin = MARGIN_SHARE * summary[row_label(noise, adam)]["metrics"][m]["estimate"]
            claim = Claim(name=f"{row} beats Adam per second", statement=f"{noise}: {row} beats Adam at equal wall time",
                          metric=m, treatment=row_label(noise, row), baseline=row_label(noise, adam), better="lower", margin=float(margin))
            verdicts.append(ClaimTest(claim, values[m][claim.treatment], values[m][claim.baseline], where=noise))
    return pairs, verdicts


def summarise_scene(cells: list[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    """Per row of one scene: the metrics' means with intervals (:func:`summarise_sequences`) and the
    mean wall time per frame with its bootstrap interval over the cells."""
    summary = summarise_sequences(cells)
    for label in summary:
        per_cell = [rows[label]["seconds_per_frame"] for _, rows in cells]
        summary[label]["seconds_per_frame"] = t_interval(per_cell).to_dict() if len(per_cell) > 1 else \
            Interval(estimate=float(per_cell[0]), low=float("nan"), high=float("nan"), n=1, method="one value").to_dict()
        summary[label].update({k: cells[0][1][label][k] for k in ("noise", "row")})
    return summary


def scene_markdown(name: str, v: dict[str, Any]) -> str:
    """One scene's table (per noise and row: wall time per frame, RTE, ATE) and its verdicts."""
    rows = []
    for label, r in v["rows"].items():
        t = Interval.from_dict(r["seconds_per_frame"])
        rows.append([label, "-" if r["row"] == "initial poses" else t.format(".3g", scale=1e3),
                     Interval.from_dict(r["metrics"]["rte_percent"]).format(".3g"), Interval.from_dict(r["metrics"]["ate_rmse_m"]).format(".2g")])
    head = ["row", "wall time per frame (ms, 95 %)", "RTE % (95 %)", "ATE RMSE m (95 %)"]
    text = f"## {name} ({len(v['cells'])} seeds)\n\n" + markdown_table(head, rows)
    pairs = [f"{noise}: {row} -> {adam or 'no Adam row took as long'}" for noise, p in v["pairs"].items() for row, adam in p.items()]
    text += "\nPairs: " + "; ".join(pairs) + ".\n"
    if v["verdicts"]:
        text += "\n" + markdown_table(*verdict_rows(v["verdicts"]))
    return text


#: Columns of ``equal_time_sequence.csv``, one line per whole-sequence run.
CSV_COLUMNS = ("scene", "seed", "noise", "row", "levels", "seconds_per_frame", "rte_percent", "rre_deg_per_100m", "ate_rmse_m", "fell_back")


def rows_csv(done: list[tuple[StudyScene, dict[str, Any]]]) -> str:
    """:data:`CSV_COLUMNS` of every run of every cell."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for sc, c in done:
        for r in c["rows"].values():
            w.writerow([sc.scene, sc.seed, r["noise"], r["row"], r["levels"] or "", f"{r['seconds_per_frame']:.6g}", f"{r['rte_percent']:.6g}",
                        f"{r['rre_deg_per_100m']:.6g}", f"{r['ate']['rmse']:.6g}", r["fell_back"]])
    return buf.getvalue()


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Per scene (pooled over its seeds): every row's means with intervals, its wall time per frame,
    the equal-time pairing and verdicts; writes ``equal_time_sequence.{json,csv,md,png}``."""
    scenes = list(dict.fromkeys(sc.scene for sc, _ in done))
    per_scene: dict[str, Any] = {}
    for name in scenes:
        cells = [(sc.key, c["rows"]) for sc, c in done if sc.scene == name]
        summary = summarise_scene(cells)
        pairs, verdicts = {}, []
        for noise in SEQUENCE_NOISE:
            pairs[noise], v = equal_time_verdicts(summary, noise)
            verdicts += v
        per_scene[name] = {"cells": [k for k, _ in cells], "rows": summary, "pairs": pairs, "verdicts": verdicts}
    prepare_output_dir(out)
    write_bytes_atomic(out / "equal_time_sequence.csv", rows_csv(done).encode())
    doc = {
        "preset": "equal-time-sequence", "settings": settings_record(s), "cells": [sc.key for sc, _ in done],
        "scenes": {sc.key: c["scene"] for sc, c in done}, "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done},
        "pose_noise": SEQUENCE_NOISE, "rows": ROWS, "method": "doc", "depth": "ground truth (with its explainability mask)",
        "alignment": "se3", "rule": RULE_TEXT, "verdict_rule": RULE, "per_scene": per_scene,
    }
    write_json_atomic(out / "equal_time_sequence.json", doc)
    text = "equal-time-sequence: DOC per optimiser, accuracy against wall time per frame\n\n" + "\n".join(
        scene_markdown(name, v) for name, v in per_scene.items()) + f"\nPairing: {RULE_TEXT}\n\nVerdicts: {RULE}\n"
    write_bytes_atomic(out / "equal_time_sequence.md", text.encode())
    plot_accuracy_against_time(per_scene, out / "equal_time_sequence.png")
    return doc


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per scene, each row's mean RTE and ATE, then the verdicts."""
    return per_scene_lines(doc["per_scene"])
