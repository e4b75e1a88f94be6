"""Study outputs: one CSV row per trial, a summary JSON and the study's PNG plots, all written atomically.

The plots (frequency of convergence against perturbation magnitude, mean error against iteration,
final-error distributions) are drawn by :mod:`docvo.viz.study_plots` from the summary.
"""

from __future__ import annotations

import csv
import io
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.perturbations import KINDS
from docvo.study.success import SuccessCriterion
from docvo.study.trials import TrialRecord
from docvo.viz.study_plots import plot_convergence_frequency, plot_error_per_iteration, plot_final_errors

CSV_COLUMNS = (
    "label", "method", "problem", "row", "kind", "rot_deg", "trans_m", "init_rot_deg", "init_trans_m",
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
                rec.label, rec.method, rec.problem, i, t.kind[i], t.rot_deg[i], t.trans_m[i],
                f"{rec.init_rot_deg[i]:.6g}", f"{rec.init_trans_m[i]:.6g}", f"{rec.final_rot_deg[i]:.6g}",
                f"{rec.final_trans_m[i]:.6g}", int(ok[i]), int(rec.best_iteration[i]), int(rec.fell_back[i]), int(rec.nonfinite[i]),
            ])
    return buf.getvalue()


def summarise(records: list[TrialRecord], criterion: SuccessCriterion) -> dict[str, Any]:
    """Per configuration label: success frequency and median final errors for every
    ``(kind, magnitude)``, the mean error per iteration, and the wall time."""
    by_label: dict[str, list[TrialRecord]] = defaultdict(list)
    for r in records:
        by_label[r.label].append(r)
    out: dict[str, Any] = {}
    for label, recs in by_label.items():
        kind = np.concatenate([r.table.kind for r in recs])
        mag = np.concatenate([r.table.magnitude() for r in recs])
        rot = np.concatenate([r.table.rot_deg for r in recs])
        trans = np.concatenate([r.table.trans_m for r in recs])
        fr = np.concatenate([r.final_rot_deg for r in recs])
        ft = np.concatenate([r.final_trans_m for r in recs])
        ok = criterion(fr, ft)
        rows = []
        for k in KINDS:
            for m in sorted(set(mag[kind == k].tolist())):
                sel = (kind == k) & (mag == m)
                rows.append({
                    "kind": k, "magnitude": m, "unit": "deg" if k == "rotation" else "m", "trials": int(sel.sum()),
                    "rot_deg": float(rot[sel][0]), "trans_m": float(trans[sel][0]),
                    "success_rate": float(ok[sel].mean()),
                    "median_final_rot_deg": float(np.median(fr[sel])), "median_final_trans_m": float(np.median(ft[sel])),
                })
        out[label] = {
            "method": recs[0].method,
            "config": recs[0].config.to_dict(),
            "problems": [r.problem for r in recs],
            "trials": int(len(fr)),
            "success_rate": float(ok.mean()),
            "median_final_rot_deg": float(np.median(fr)),
            "median_final_trans_m": float(np.median(ft)),
            "by_magnitude": rows,
            "mean_rot_err_deg_per_iteration": np.concatenate([r.rot_err_deg for r in recs], axis=1).mean(1).tolist(),
            "mean_trans_err_m_per_iteration": np.concatenate([r.trans_err_m for r in recs], axis=1).mean(1).tolist(),
            "seconds": float(sum(r.seconds for r in recs)),
            # every pyramid level's iterations count (a coarse one is cheaper, but still one step)
            "trial_iterations_per_second": float(
                len(fr) * sum(recs[0].config.level_iterations) / max(sum(r.seconds for r in recs), 1e-9)),
        }
    return out


#: Columns of ``optimizers_sequence.csv``, one line per whole-sequence run.
SEQUENCE_CSV_COLUMNS = (
    "scene", "noise", "method", "optimizer", "levels", "rte_percent", "rre_deg_per_100m", "ate_rmse_m",
    "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "fell_back", "seconds",
)


def write_sequence_rows_csv(path: Path, rows: dict[str, dict[str, Any]]) -> None:
    """``SEQUENCE_CSV_COLUMNS`` of each whole-sequence row (an evaluation's ``to_dict()`` plus
    ``scene``, ``noise``, ``method``, ``optimizer``, ``levels``, ``fell_back``, ``seconds``)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SEQUENCE_CSV_COLUMNS)
    for r in rows.values():
        w.writerow([r["scene"], r["noise"], r["method"], r["optimizer"] or "", r["levels"] or "", f"{r['rte_percent']:.6g}",
                    f"{r['rre_deg_per_100m']:.6g}", f"{r['ate']['rmse']:.6g}", f"{r['rpe_trans']['rmse']:.6g}",
                    f"{r['rpe_rot']['rmse']:.6g}", r["fell_back"], f"{r['seconds']:.3f}"])
    write_bytes_atomic(path, buf.getvalue().encode())


def write_study(out: Path, records: list[TrialRecord], criterion: SuccessCriterion, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write ``trials.csv``, ``summary.json``, ``perturbations.csv`` and the three plots into ``out``."""
    out = prepare_output_dir(out)
    if not records:
        raise ValueError("write_study: no trial records")
    write_bytes_atomic(out / "trials.csv", trials_csv(records, criterion).encode())
    records[0].table.save(out / "perturbations.csv")
    summary = summarise(records, criterion)
    doc = {"criterion": criterion.to_dict(), "perturbation_seed": records[0].table.seed, "configurations": summary, **(extra or {})}
    write_json_atomic(out / "summary.json", doc)
    plot_convergence_frequency(summary, out / "convergence_frequency.png", criterion.rot_deg, criterion.trans_m)
    plot_error_per_iteration(summary, out / "error_per_iteration.png")
    labels = dict.fromkeys(r.label for r in records)
    final_errors = {
        l: (np.concatenate([r.final_rot_deg for r in records if r.label == l]), np.concatenate([r.final_trans_m for r in records if r.label == l]))
        for l in labels
    }
    plot_final_errors(final_errors, out / "final_errors.png")
    return doc
