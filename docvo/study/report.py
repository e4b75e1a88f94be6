"""Outputs of the perturbation-table presets over a campaign of (scene, seed) cells: one CSV row per
trial, a summary JSON with intervals, paired comparisons and verdicts, a Markdown table, the
timings, and the study's PNG plots, all written atomically.

Every figure carries its uncertainty (:mod:`docvo.study.intervals`), and the cell is the unit: a
success rate is the mean of the per-cell success rates with its t interval over cells (stratified
by scene); a comparison between two rows is the *paired* difference of their per-cell success rates
(the same cell, hence the same scene, seed and perturbations, under both rows) with its t interval;
claims are judged as one family by :func:`docvo.study.verdicts.judge_family`.  Trials of one cell
share its rendered scene, so they are never counted as independent.  With one cell there is no
interval over cells, and every verdict is *inconclusive*.

Wall times are measurements, not results: they go to ``timings.json`` (and ``error_vs_time.png``),
so that ``summary.json``, ``trials.csv`` and the other figures are byte-identical however many
workers computed the cells.
"""

from __future__ import annotations

import csv
import io
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval, paired_difference, t_interval
from docvo.study.perturbations import KINDS
from docvo.study.success import SuccessCriterion
from docvo.study.tables import markdown_table, verdict_lines, verdict_rows
from docvo.study.trials import TrialRecord
from docvo.study.seeds import is_confirmatory
from docvo.study.verdicts import RULE, Claim, ClaimTest, claim_tests, judge_family
from docvo.viz.study_plots import plot_convergence_frequency, plot_error_per_iteration, plot_final_errors, plot_paired_differences

CSV_COLUMNS = (
    "scene", "seed", "label", "method", "problem", "row", "kind", "rot_deg", "trans_m", "init_rot_deg", "init_trans_m",
    "final_rot_deg", "final_trans_m", "success", "best_iteration", "fell_back", "nonfinite",
)


def trials_csv(records: Iterable[TrialRecord], criterion: SuccessCriterion) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for rec in records:
        ok = criterion(rec.final_rot_deg, rec.final_trans_m)
        t = rec.table
        for i in range(len(t)):
            w.writerow([
                rec.scene, rec.seed, rec.label, rec.method, rec.problem, i, t.kind[i], t.rot_deg[i], t.trans_m[i],
                f"{rec.init_rot_deg[i]:.6g}", f"{rec.init_trans_m[i]:.6g}", f"{rec.final_rot_deg[i]:.6g}",
                f"{rec.final_trans_m[i]:.6g}", int(ok[i]), int(rec.best_iteration[i]), int(rec.fell_back[i]), int(rec.nonfinite[i]),
            ])
    return buf.getvalue()


def _cell_figures(recs: list[TrialRecord], criterion: SuccessCriterion) -> dict[str, Any]:
    fr = np.concatenate([r.final_rot_deg for r in recs])
    ft = np.concatenate([r.final_trans_m for r in recs])
    ok = criterion(fr, ft)
    return {"scene": recs[0].scene, "trials": int(len(ok)), "successes": int(ok.sum()), "success_rate": float(ok.mean()),
            "median_final_rot_deg": float(np.median(fr)), "median_final_trans_m": float(np.median(ft))}


def _over_cells(rates: dict[str, float], scenes: dict[str, str]) -> dict[str, Any]:
    """The t interval (stratified by scene) of per-cell ``rates`` (cell key -> rate)."""
    return t_interval(list(rates.values()), strata=[scenes[k] for k in rates]).to_dict()


def summarise(records: list[TrialRecord], criterion: SuccessCriterion) -> dict[str, Any]:
    """Per configuration label: the success rate (mean of the per-cell rates; every cell runs the
    same table) with its t interval over cells (``success_interval``, stratified by scene), the
    median final errors (pooled, descriptive), per ``(kind, magnitude)`` the same over cells, per
    scene the same over that scene's cells, per cell (``cells``: ``key -> figures``) its own
    figures, and the mean error per iteration."""
    by_label: dict[str, list[TrialRecord]] = defaultdict(list)
    for r in records:
        by_label[r.label].append(r)
    out: dict[str, Any] = {}
    for label, recs in by_label.items():
        by_cell: dict[str, list[TrialRecord]] = defaultdict(list)
        for r in recs:
            by_cell[r.cell].append(r)
        cells = {key: _cell_figures(rs, criterion) for key, rs in by_cell.items()}
        scene_of = {key: c["scene"] for key, c in cells.items()}
        fr = np.concatenate([r.final_rot_deg for r in recs])
        ft = np.concatenate([r.final_trans_m for r in recs])
        rows = []
        for k in KINDS:
            sizes = sorted({m for r in recs for m in r.table.magnitude()[r.table.kind == k].tolist()})
            for m in sizes:
                per_cell, rot, trans, finals_r, finals_t = {}, None, None, [], []
                for key, rs in by_cell.items():
                    ok, n = 0, 0
                    for r in rs:
                        sel = (r.table.kind == k) & (r.table.magnitude() == m)
                        ok += int(criterion(r.final_rot_deg[sel], r.final_trans_m[sel]).sum())
                        n += int(sel.sum())
                        finals_r.append(r.final_rot_deg[sel])
                        finals_t.append(r.final_trans_m[sel])
                        if rot is None and sel.any():
                            rot, trans = float(r.table.rot_deg[sel][0]), float(r.table.trans_m[sel][0])
                    per_cell[key] = ok / n
                rows.append({
                    "kind": k, "magnitude": m, "unit": "deg" if k == "rotation" else "m",
                    "trials": int(sum(a.size for a in finals_r)), "rot_deg": rot, "trans_m": trans,
                    "success_rate": float(np.mean(list(per_cell.values()))),
                    "success_interval": _over_cells(per_cell, scene_of),
                    "median_final_rot_deg": float(np.median(np.concatenate(finals_r))),
                    "median_final_trans_m": float(np.median(np.concatenate(finals_t))),
                })
        scenes = {}
        for scene in dict.fromkeys(scene_of.values()):
            mine = {key: c["success_rate"] for key, c in cells.items() if c["scene"] == scene}
            f = _cell_figures([r for r in recs if r.scene == scene], criterion)
            scenes[scene] = {**f, "cells": len(mine), "success_rate": float(np.mean(list(mine.values()))),
                             "success_interval": t_interval(list(mine.values())).to_dict()}
        rates = {key: c["success_rate"] for key, c in cells.items()}
        out[label] = {
            "method": recs[0].method,
            "config": recs[0].config.to_dict(),
            "problems": list(dict.fromkeys(r.problem for r in recs)),
            "trials": int(len(fr)),
            "success_rate": float(np.mean(list(rates.values()))),
            "success_interval": _over_cells(rates, scene_of),
            "median_final_rot_deg": float(np.median(fr)),
            "median_final_trans_m": float(np.median(ft)),
            "by_magnitude": rows,
            "scenes": scenes,
            "cells": cells,
            # a hypothesis a method failed on has no iterates (NaN): the means are over the others
            "mean_rot_err_deg_per_iteration": _nanmean_rows(np.concatenate([r.rot_err_deg for r in recs], axis=1)),
            "mean_trans_err_m_per_iteration": _nanmean_rows(np.concatenate([r.trans_err_m for r in recs], axis=1)),
        }
    return out


def timings(records: list[TrialRecord]) -> dict[str, Any]:
    """Wall time per configuration (all cells) and its trial-iterations per second (every pyramid
    level's iterations count: a coarse one is cheaper, but still one step)."""
    by_label: dict[str, list[TrialRecord]] = defaultdict(list)
    for r in records:
        by_label[r.label].append(r)
    out = {}
    for label, recs in by_label.items():
        seconds = sum(r.seconds for r in recs)
        n = sum(len(r.table) for r in recs)
        out[label] = {"seconds": float(seconds),
                      "trial_iterations_per_second": float(n * sum(recs[0].config.level_iterations) / max(seconds, 1e-9))}
    return out


def cell_values(summary: dict[str, Any], metric: str = "success_rate") -> dict[str, list[float]]:
    """``label -> [metric of each cell]``, cells in the order of the first label (every label has the
    same cells: a campaign runs every configuration on every cell)."""
    labels = list(summary)
    keys = list(summary[labels[0]]["cells"])
    for label in labels:
        if list(summary[label]["cells"]) != keys:
            raise ValueError(f"configuration {label!r} has cells {list(summary[label]['cells'])}, expected {keys}")
    return {label: [summary[label]["cells"][k][metric] for k in keys] for label in labels}


def cell_strata(summary: dict[str, Any]) -> list[str]:
    """The scene of each cell, in the order of :func:`cell_values`."""
    return [c["scene"] for c in next(iter(summary.values()))["cells"].values()]


def cell_seeds(summary: dict[str, Any]) -> list[int]:
    """The seed of each cell (from its key ``SCENE-seedN``), in the order of :func:`cell_values`."""
    return [int(key.rsplit("-seed", 1)[1]) for key in next(iter(summary.values()))["cells"]]


def compare_to(summary: dict[str, Any], reference: str, metric: str = "success_rate") -> list[dict[str, Any]]:
    """Every other label against ``reference``: the paired difference (label - reference) of the
    per-cell ``metric`` with its t interval over cells, stratified by scene (higher is better)."""
    values = cell_values(summary, metric)
    strata = cell_strata(summary)
    out = []
    for label in values:
        if label == reference:
            continue
        out.append({"treatment": label, "baseline": reference, "metric": metric,
                    "difference": paired_difference(values[label], values[reference], strata).to_dict()})
    return out


def judge_claims(summary: dict[str, Any], claims: Sequence[Claim], tests: Sequence[ClaimTest] = ()) -> list[dict[str, Any]]:
    """The verdicts on ``claims`` (each on its own metric's per-cell values in ``summary``; a metric
    the cells lack is a ValueError naming it) and on a preset's own ``tests`` (evidence it derives
    itself, e.g. at equal wall time), as one family, labelled confirmatory when every cell's seed
    lies in the confirmatory range."""
    if not claims and not tests:
        return []
    strata = cell_strata(summary)
    figures = next(iter(next(iter(summary.values()))["cells"].values()))
    family: list[ClaimTest] = []
    for c in claims:
        if c.metric not in figures:
            raise ValueError(f"claim {c.name!r} is on metric {c.metric!r}, which the cells lack; they have {', '.join(figures)}")
        family += claim_tests([c], cell_values(summary, c.metric), strata)
    return judge_family([*family, *tests], confirmatory=is_confirmatory(cell_seeds(summary)))


def _nanmean_rows(a: np.ndarray) -> list[float]:
    with np.errstate(invalid="ignore"):
        counts = np.isfinite(a).sum(1)
        return np.where(counts > 0, np.nansum(np.where(np.isfinite(a), a, 0.0), 1) / np.maximum(counts, 1), np.nan).tolist()


def write_study(
    out: Path,
    records: list[TrialRecord],
    criterion: SuccessCriterion,
    extra: dict[str, Any] | None = None,
    claims: Sequence[Claim] = (),
    title: str = "",
    reference: str | None = None,
    tests: Sequence[ClaimTest] = (),
) -> dict[str, Any]:
    """Write ``trials.csv``, ``summary.json``, ``summary.md``, ``timings.json``, one
    ``perturbations/seedN.csv`` per seed and the plots into ``out``; the summary compares every
    configuration with ``reference`` (default: the first) and judges ``claims`` (success rate per cell) and the preset's
    own ``tests`` as one family by the rule of :mod:`docvo.study.verdicts`."""
    if not records:
        raise ValueError("write_study: no trial records")
    out = prepare_output_dir(out)
    write_bytes_atomic(out / "trials.csv", trials_csv(records, criterion).encode())
    tables = {r.cell: r.table for r in records}
    prepare_output_dir(out / "perturbations")
    for key, table in tables.items():
        table.save(out / "perturbations" / f"{key}.csv")
    summary = summarise(records, criterion)
    reference = reference or next(iter(summary))
    if reference not in summary:
        raise ValueError(f"write_study: reference {reference!r} is none of the configurations {list(summary)}")
    comparisons = compare_to(summary, reference)
    verdicts = judge_claims(summary, claims, tests)
    cells = list(next(iter(summary.values()))["cells"])
    doc = {"criterion": criterion.to_dict(), "cells": cells, "reference": reference, "perturbation_tables": list(tables), "configurations": summary,
           "comparisons": comparisons, "verdicts": verdicts, "verdict_rule": RULE,
           "method_failures": [f for r in records for f in r.failures], **(extra or {})}
    write_json_atomic(out / "summary.json", doc)
    write_json_atomic(out / "timings.json", {"configurations": timings(records)})
    write_bytes_atomic(out / "summary.md", summary_markdown(doc, title).encode())
    plot_convergence_frequency(summary, out / "convergence_frequency.png", criterion.rot_deg, criterion.trans_m)
    plot_error_per_iteration(summary, out / "error_per_iteration.png")
    plot_paired_differences(comparisons, out / "paired_differences.png", f"success rate minus {reference!r}, per cell")
    labels = dict.fromkeys(r.label for r in records)
    final_errors = {
        l: (np.concatenate([r.final_rot_deg for r in records if r.label == l]), np.concatenate([r.final_trans_m for r in records if r.label == l]))
        for l in labels
    }
    plot_final_errors(final_errors, out / "final_errors.png")
    return doc


#: A perturbation size is inside a configuration's *reliable basin* when the lower bound of the t
#: interval over cells of its per-cell success rate, and of every smaller size of its kind, is at
#: least this.
RELIABLE_SUCCESS = 0.8


def reliable_basin(configuration: dict[str, Any], kind: str, floor: float = RELIABLE_SUCCESS) -> str:
    """The largest perturbation of ``kind`` up to which every size's lower bound (t interval of the
    per-cell success rates) is at least ``floor`` (``"-"`` if the smallest already falls short), as text: ``2 deg``, ``10 cm``,
    ``1 deg + 10 cm``."""
    reached = None
    for r in configuration["by_magnitude"]:
        if r["kind"] != kind:
            continue
        low = r["success_interval"]["low"]
        if low is None or low < floor:
            break
        reached = r
    if reached is None:
        return "-"
    if kind == "rotation":
        return f"{reached['rot_deg']:g} deg"
    if kind == "translation":
        return f"{100 * reached['trans_m']:g} cm"
    return f"{reached['rot_deg']:g} deg + {100 * reached['trans_m']:g} cm"


def summary_markdown(doc: dict[str, Any], title: str = "") -> str:
    """The summary's headline table (success over cells with its t interval, the paired difference
    with the reference row, the reliable basin), the per-scene table, then the verdicts and the
    rule, as Markdown: the README's study tables are pasted from it."""
    summary = doc["configurations"]
    n_cells = len(doc["cells"])
    diffs = {c["treatment"]: c["difference"] for c in doc["comparisons"]}
    reference = doc["reference"]
    rows = []
    for label, c in summary.items():
        rows.append([label, percent_interval(c["success_interval"]),
                     "reference" if label == reference else percent_interval(diffs[label], signed=True),
                     f"{c['median_final_rot_deg']:.3f} deg, {100 * c['median_final_trans_m']:.2f} cm",
                     " / ".join(reliable_basin(c, k) for k in KINDS)])
    head = ["configuration", f"success, mean over {n_cells} cells (95 % t)", f"paired difference vs {reference} (points)",
            "median final error (pooled)", f"reliable basin: rotation / translation / combined (lower bound >= {RELIABLE_SUCCESS:.0%})"]
    text = (f"{title}\n\n" if title else "") + f"Cells: {', '.join(doc['cells'])}.\n\n" + markdown_table(head, rows)
    scenes = list(next(iter(summary.values()))["scenes"])
    if len(scenes) > 1:
        text += "\n" + markdown_table(["configuration"] + [f"success, {sc} ({summary[reference]['scenes'][sc]['cells']} cells, 95 % t)" for sc in scenes],
                                      [[label] + [percent_interval(c["scenes"][sc]["success_interval"]) for sc in scenes] for label, c in summary.items()])
    if doc.get("verdicts"):
        text += "\n" + markdown_table(*verdict_rows(doc["verdicts"], scale=100, unit=" points"))
        text += f"\nRule: {doc['verdict_rule']}\n"
    return text


def configuration_lines(doc: dict[str, Any]) -> list[str]:
    """The lines ``docvo study`` prints for a :func:`write_study` document: each row's success over
    cells with its 95 % t interval and its median final errors."""
    cells = doc["cells"]
    lines = [f"over {len(cells)} cell{'s' if len(cells) != 1 else ''} ({', '.join(cells)}); success, mean over cells (95 % t):"]
    for label, c in doc["configurations"].items():
        lines.append(f"  {label:<34} success {percent_interval(c['success_interval']):<26} "
                     f"median final error {c['median_final_rot_deg']:.3f} deg, {c['median_final_trans_m']:.4f} m")
    return lines


def study_lines(doc: dict[str, Any]) -> list[str]:
    """:func:`configuration_lines`, then the verdicts of the document's claims."""
    return configuration_lines(doc) + verdict_lines(doc["verdicts"])


def percent_interval(d: dict[str, Any], signed: bool = False) -> str:
    """An interval of a rate (``Interval.to_dict()``) in percent, its bounds clipped to [0, 100] %
    (a t interval over few cells can leave the range a rate lives in), or of a difference of rates in
    signed points (unclipped)."""
    iv = Interval.from_dict(d)
    if signed:
        return iv.format("+.1f", scale=100)
    if iv.has_interval:
        iv = Interval(estimate=iv.estimate, low=max(0.0, iv.low), high=min(1.0, iv.high), n=iv.n, method=iv.method,
                      confidence=iv.confidence)
    return iv.format(".1f", scale=100, unit=" %")


#: Columns of ``optimizers_sequence.csv``, one line per whole-sequence run.
SEQUENCE_CSV_COLUMNS = (
    "scene", "seed", "noise", "method", "optimizer", "levels", "rte_percent", "rre_deg_per_100m", "ate_rmse_m",
    "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "fell_back",
)


def write_sequence_rows_csv(path: Path, rows: Iterable[dict[str, Any]]) -> None:
    """``SEQUENCE_CSV_COLUMNS`` of each whole-sequence row (an evaluation's ``to_dict()`` plus
    ``scene``, ``seed``, ``noise``, ``method``, ``optimizer``, ``levels`` and ``fell_back``)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SEQUENCE_CSV_COLUMNS)
    for r in rows:
        w.writerow([r["scene"], r["seed"], r["noise"], r["method"], r["optimizer"] or "", r["levels"] or "", f"{r['rte_percent']:.6g}",
                    f"{r['rre_deg_per_100m']:.6g}", f"{r['ate']['rmse']:.6g}", f"{r['rpe_trans']['rmse']:.6g}",
                    f"{r['rpe_rot']['rmse']:.6g}", r["fell_back"]])
    write_bytes_atomic(path, buf.getvalue().encode())
