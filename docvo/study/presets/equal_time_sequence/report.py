"""The ``equal-time-sequence`` report: per scene, every row's means with intervals and its wall time
per frame; per scene and noise, each second-order row against Adam at the same wall time, cell by
cell (:func:`adam_at_time`), judged as one family (:data:`CLAIMS`), with both neighbouring Adam rows
and the time ratios described (``equal_time_sequence.{json,csv,md,png}``)."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval, paired_difference, t_interval
from docvo.study.presets.equal_time_sequence.cell import ROWS, row_label
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE
from docvo.study.seeds import is_confirmatory
from docvo.study.sequence_report import SEQUENCE_METRICS, cell_values, per_scene_lines, summarise_sequences
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, ClaimTest, judge_family
from docvo.viz.study_plots import plot_accuracy_against_time

#: The Adam rows (the curve of accuracy against time that a second-order row is set against) and
#: the second-order rows.
ADAM_ROWS = ("Adam (paper)", "Adam, 60 iterations", "Adam, 100 iterations")
SECOND_ORDER_ROWS = ("Gauss-Newton, 3 levels", "Levenberg-Marquardt, 3 levels")

#: The baseline of every claim: Adam's metric at the second-order row's own time in each cell.
ADAM_AT_EQUAL_TIME = "Adam at the same wall time (interpolated per cell)"

#: Fewer usable cells than this give no verdict (one cell has no interval).
MIN_CELLS = 2


def _claims(row: str) -> dict[str, tuple[Claim, ...]]:
    """``row`` beats Adam at equal wall time, per scene kind: on the street decided on RTE (margin
    0.05 points of %, the ablation's) with ATE secondary (3 mm); in the room on ATE (3 mm), whose
    RTE over 0.1-1.7 m walks is too large and noisy to decide on."""
    street = Claim(f"{row} beats Adam per second", f"{row} beats Adam at equal wall time", "rte_percent", row, ADAM_AT_EQUAL_TIME,
                   "lower", margin=0.05)
    room = Claim(street.name, street.statement, "ate_rmse_m", row, ADAM_AT_EQUAL_TIME, "lower", margin=0.003)
    return {"street": (street, street.on("ate_rmse_m", 0.003)), "room": (room,)}


#: The claims, declared before any confirmatory run: scene kind -> second-order row -> its primary
#: claim and secondary tests.  A scene other than ``street`` (and its variants) or ``room`` gets no
#: verdicts, only the descriptive comparisons.
CLAIMS: dict[str, dict[str, tuple[Claim, ...]]] = {
    kind: {row: _claims(row)[kind] for row in SECOND_ORDER_ROWS} for kind in ("street", "room")
}

RULE_TEXT = (
    "A row's wall time per frame is its median over the scene's cells (a property of the code on this "
    "host, measured once per cell; the median keeps a load spike on one cell's row out of it). In each "
    "cell, Adam's metric at the second-order row's median time is interpolated linearly between the two "
    "Adam rows whose median times bracket it; where none do, no cell is usable, and with fewer than 2 "
    "usable cells there is no verdict. The claim 'the row beats Adam at equal wall time' is judged on "
    "the row's per-cell values against the interpolated ones, every scene, noise and row in one family. "
    "Both neighbouring Adam rows (the fastest Adam row at least as slow as the row and the slowest at "
    "least as fast, by median time) are compared descriptively, with the time ratio row / Adam row (t "
    "interval over the cells' ratios)."
)


def scene_kind(scene: str) -> str | None:
    """The kind of :data:`CLAIMS` a scene's claims are ("street" for the street and its variants,
    "room"), None for a scene without declared claims."""
    base = scene.split("-", 1)[0]
    return base if base in CLAIMS else None


def adam_at_time(t: float, adam_times: Sequence[float], adam_values: Sequence[float]) -> float | None:
    """One cell's Adam metric at wall time ``t``: linear interpolation between the two Adam rows
    whose times (``adam_times``, any order) bracket ``t``, None when ``t`` lies outside them.

    >>> adam_at_time(0.25, [0.1, 0.2, 0.3], [3.0, 2.0, 1.5])
    1.75
    """
    order = np.argsort(np.asarray(adam_times, dtype=np.float64), kind="stable")
    times = np.asarray(adam_times, dtype=np.float64)[order]
    values = np.asarray(adam_values, dtype=np.float64)[order]
    if not times[0] <= t <= times[-1]:
        return None
    i = min(int(np.searchsorted(times, t, side="right")), times.size - 1)
    lo, hi = times[i - 1], times[i]
    if hi == lo:
        return float(values[i])
    return float(values[i - 1] + (values[i] - values[i - 1]) * (t - lo) / (hi - lo))


def summarise_scene(cells: list[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    """Per row of one scene: the metrics' means with intervals (:func:`summarise_sequences`), the
    per-cell wall time per frame and its mean with its t interval over the cells."""
    summary = summarise_sequences(cells)
    for label in summary:
        per_cell = {key: float(rows[label]["seconds_per_frame"]) for key, rows in cells}
        for key, t in per_cell.items():
            summary[label]["cells"][key]["seconds_per_frame"] = t
        summary[label]["seconds_per_frame"] = t_interval(list(per_cell.values())).to_dict()
        summary[label].update({k: cells[0][1][label][k] for k in ("noise", "row")})
    return summary


def _neighbour(summary: dict[str, Any], noise: str, row: str, adam: str) -> dict[str, Any]:
    """``row`` against one Adam row: paired differences (positive = ``row`` better, descriptive) and
    the time ratio row / Adam row with its t interval over the cells."""
    t = cell_values(summary, "seconds_per_frame")
    ratio = np.asarray(t[row_label(noise, row)]) / np.asarray(t[row_label(noise, adam)])
    out = {"adam_row": adam, "time_ratio": t_interval(ratio).to_dict(), "difference": {}}
    for m in SEQUENCE_METRICS:
        v = cell_values(summary, m)
        out["difference"][m] = paired_difference(v[row_label(noise, adam)], v[row_label(noise, row)]).to_dict()
    return out


def equal_time(summary: dict[str, Any], noise: str, row: str) -> dict[str, Any]:
    """``row`` of ``noise`` against Adam at its median time, cell by cell (:func:`adam_at_time` at the
    rows' median times over the cells): the usable cells, the interpolated Adam values, the paired
    differences (positive = ``row`` better) and both neighbouring Adam rows by median time
    (:func:`_neighbour`; None where there is none)."""
    keys = list(summary[row_label(noise, row)]["cells"])
    t = cell_values(summary, "seconds_per_frame")
    median_t = {a: float(np.median(t[row_label(noise, a)])) for a in (*ADAM_ROWS, row)}
    interpolated: dict[str, list[float | None]] = {}
    for m in SEQUENCE_METRICS:
        v = cell_values(summary, m)
        interpolated[m] = [adam_at_time(median_t[row], [median_t[a] for a in ADAM_ROWS],
                                        [v[row_label(noise, a)][k] for a in ADAM_ROWS]) for k in range(len(keys))]
    usable = [k for k in range(len(keys)) if interpolated["rte_percent"][k] is not None]
    out: dict[str, Any] = {"cells_used": [keys[k] for k in usable], "unusable_cells": [keys[k] for k in range(len(keys)) if k not in usable],
                           "adam_interpolated": {m: dict(zip(keys, v)) for m, v in interpolated.items()}, "difference": {}}
    for m in SEQUENCE_METRICS:
        if usable:
            own = [cell_values(summary, m)[row_label(noise, row)][k] for k in usable]
            out["difference"][m] = paired_difference([interpolated[m][k] for k in usable], own).to_dict()
    slower = [a for a in ADAM_ROWS if median_t[a] >= median_t[row]]
    faster = [a for a in ADAM_ROWS if median_t[a] <= median_t[row]]
    out["median_seconds_per_frame"] = median_t
    out["neighbours"] = {
        "faster": _neighbour(summary, noise, row, max(faster, key=median_t.__getitem__)) if faster else None,
        "slower": _neighbour(summary, noise, row, min(slower, key=median_t.__getitem__)) if slower else None,
    }
    return out


def claim_family(per_scene: dict[str, Any]) -> list[ClaimTest]:
    """The tests of :data:`CLAIMS` for every scene with declared claims, noise and second-order row
    with at least :data:`MIN_CELLS` usable cells, as one family."""
    tests = []
    for scene, v in per_scene.items():
        kind = scene_kind(scene)
        if kind is None:
            continue
        for noise, rows in v["equal_time"].items():
            for row, e in rows.items():
                keys = e["cells_used"]
                if len(keys) < MIN_CELLS:
                    continue
                for c in CLAIMS[kind][row]:
                    own = [v["rows"][row_label(noise, row)]["cells"][k][c.metric] for k in keys]
                    adam = [e["adam_interpolated"][c.metric][k] for k in keys]
                    tests.append(ClaimTest(c, own, adam, where=f"{scene}, {noise}",
                                           extra={"cells_used": len(keys), "cells": len(keys) + len(e["unusable_cells"])}))
    return tests


def _ms(iv: dict[str, Any]) -> str:
    return Interval.from_dict(iv).format(".3g", scale=1e3)


def scene_markdown(name: str, v: dict[str, Any]) -> str:
    """One scene's table (per noise and row: wall time per frame, RTE, ATE) and its equal-time table."""
    rows = []
    for label, r in v["rows"].items():
        rows.append([label, "-" if r["row"] == "initial poses" else _ms(r["seconds_per_frame"]),
                     Interval.from_dict(r["metrics"]["rte_percent"]).format(".3g"), Interval.from_dict(r["metrics"]["ate_rmse_m"]).format(".2g")])
    head = ["row", "wall time per frame (ms, 95 % t)", "RTE % (95 % t)", "ATE RMSE m (95 % t)"]
    text = f"## {name} ({len(v['cells'])} seeds)\n\n" + markdown_table(head, rows)
    eq = []
    for noise, by_row in v["equal_time"].items():
        for row, e in by_row.items():
            n, total = len(e["cells_used"]), len(e["cells_used"]) + len(e["unusable_cells"])
            diff = lambda d, m: Interval.from_dict(d[m]).format("+.3g") if m in d else "-"  # noqa: E731
            neighbours = []
            for side in ("faster", "slower"):
                nb = e["neighbours"][side]
                neighbours.append("none" if nb is None else
                                  f"{nb['adam_row']}: time ratio {Interval.from_dict(nb['time_ratio']).format('.3g')}, "
                                  f"RTE {diff(nb['difference'], 'rte_percent')}, ATE {diff(nb['difference'], 'ate_rmse_m')}")
            used = f"{n} of {total}" + (f" (outside the Adam rows' times: {', '.join(e['unusable_cells'])})" if e["unusable_cells"] else "")
            eq.append([noise, row, used, diff(e["difference"], "rte_percent"), diff(e["difference"], "ate_rmse_m"), *neighbours])
    head = ["noise", "row", "usable cells", "RTE vs Adam at equal time (points, + = row better)", "ATE vs Adam at equal time (m)",
            "faster Adam neighbour (row / Adam time; differences, + = row better)", "slower Adam neighbour"]
    return text + "\nEqual time (descriptive; the verdicts are below):\n\n" + markdown_table(head, eq)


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
    """Per scene (pooled over its seeds): every row's means with intervals and its wall time per
    frame, the equal-time comparisons per noise and second-order row, and the family's verdicts;
    writes ``equal_time_sequence.{json,csv,md,png}``."""
    per_scene: dict[str, Any] = {}
    for name in dict.fromkeys(sc.scene for sc, _ in done):
        summary = summarise_scene([(sc.key, c["rows"]) for sc, c in done if sc.scene == name])
        per_scene[name] = {"cells": [sc.key for sc, _ in done if sc.scene == name], "rows": summary,
                           "equal_time": {noise: {row: equal_time(summary, noise, row) for row in SECOND_ORDER_ROWS} for noise in SEQUENCE_NOISE}}
    confirmatory = is_confirmatory(sc.seed for sc, _ in done)
    verdicts = judge_family(claim_family(per_scene), confirmatory)
    prepare_output_dir(out)
    write_bytes_atomic(out / "equal_time_sequence.csv", rows_csv(done).encode())
    doc = {
        "preset": "equal-time-sequence", "settings": settings_record(s), "cells": [sc.key for sc, _ in done],
        "scenes": {sc.key: c["scene"] for sc, c in done}, "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done},
        "pose_noise": SEQUENCE_NOISE, "rows": ROWS, "method": "doc", "depth": "ground truth (with its explainability mask)",
        "alignment": "se3", "equal_time_rule": RULE_TEXT, "claims": {k: {r: [vars(c) for c in cs] for r, cs in v.items()} for k, v in CLAIMS.items()},
        "confirmatory": confirmatory, "verdicts": verdicts, "verdict_rule": RULE, "per_scene": per_scene,
    }
    write_json_atomic(out / "equal_time_sequence.json", doc)
    status = "confirmatory (every seed 1000 and up)" if confirmatory else "exploratory (seeds below the confirmatory range 1000 and up)"
    without = [n for n in per_scene if scene_kind(n) is None]
    text = ("equal-time-sequence: DOC per optimiser, accuracy against wall time per frame\n\n" + "\n".join(
        scene_markdown(name, v) for name, v in per_scene.items()) + f"\nEqual time: {RULE_TEXT}\n\n"
        + f"Verdicts, {status}, one family of {len(verdicts)} tests (street: RTE primary, margin 0.05 points, ATE secondary, 3 mm; "
        "room: ATE primary, 3 mm)" + (f"; no claims are declared for {', '.join(without)}" if without else "") + ":\n\n"
        + (markdown_table(*verdict_rows(verdicts)) if verdicts else "none (fewer than 2 usable cells everywhere)\n") + f"\nRule: {RULE}\n")
    write_bytes_atomic(out / "equal_time_sequence.md", text.encode())
    plot_accuracy_against_time(per_scene, out / "equal_time_sequence.png", curve=ADAM_ROWS)
    return doc


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per scene, each row's mean RTE and ATE, then its verdicts."""
    return per_scene_lines({n: {**v, "verdicts": [d for d in doc["verdicts"] if d["where"].split(", ", 1)[0] == n]}
                            for n, v in doc["per_scene"].items()})
