"""Study outputs: one CSV row per trial, a summary JSON and PNG plots, all written atomically.

Plots: frequency of convergence against perturbation magnitude (one panel per perturbation kind,
one line per configuration), mean error against iteration, and final-error distributions.
"""

from __future__ import annotations

import csv
import io
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.viz.figures import new_figure, save_figure
from docvo.study.success import SuccessCriterion
from docvo.study.trials import TrialRecord

CSV_COLUMNS = (
    "label", "method", "problem", "row", "kind", "rot_deg", "trans_m", "init_rot_deg", "init_trans_m",
    "final_rot_deg", "final_trans_m", "success", "best_iteration", "fell_back", "nonfinite",
)
KINDS = ("rotation", "translation", "combined")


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


def plot_convergence_frequency(summary: dict[str, Any], path: Path, criterion: SuccessCriterion) -> None:
    kinds = [k for k in KINDS if any(r["kind"] == k for s in summary.values() for r in s["by_magnitude"])]
    fig = new_figure(figsize=(4.2 * len(kinds), 3.4))
    axes = fig.subplots(1, len(kinds), squeeze=False)
    for ax, k in zip(axes[0], kinds):
        for label, s in summary.items():
            rows = [r for r in s["by_magnitude"] if r["kind"] == k]
            ax.plot([r["magnitude"] for r in rows], [r["success_rate"] for r in rows], marker="o", label=label)
        rows = [r for r in next(iter(summary.values()))["by_magnitude"] if r["kind"] == k]
        ax.set_xscale("log")
        ax.minorticks_off()
        if k == "combined":
            ticks = [f"{r['rot_deg']:g} deg\n{r['trans_m']:g} m" for r in rows]
            xlabel = "perturbation (rotation and translation)"
        else:
            ticks = [f"{r['magnitude']:g}" for r in rows]
            xlabel = f"perturbation ({'deg' if k == 'rotation' else 'm'})"
        ax.set_xticks([r["magnitude"] for r in rows], ticks, fontsize=7)
        ax.set(xlabel=xlabel, ylabel="frequency of convergence", title=k, ylim=(-0.03, 1.03))
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7)
    fig.suptitle(f"success: rotation < {criterion.rot_deg} deg and translation < {criterion.trans_m} m", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_error_per_iteration(summary: dict[str, Any], path: Path, against: str = "iteration") -> None:
    """Mean rotation and translation error of the table per iterate, against the iteration or
    (``against="time"``) the wall time, the iterations spread evenly over each configuration's
    measured ``seconds``."""
    if against not in ("iteration", "time"):
        raise ValueError(f"against must be 'iteration' or 'time', got {against!r}")
    fig = new_figure(figsize=(9, 3.4))
    a, b = fig.subplots(1, 2)
    for label, s in summary.items():
        rot = s["mean_rot_err_deg_per_iteration"]
        x = np.arange(len(rot)) if against == "iteration" else np.linspace(0, s["seconds"], len(rot))
        a.plot(x, rot, label=label)
        b.plot(x, s["mean_trans_err_m_per_iteration"], label=label)
    xlabel = "iteration" if against == "iteration" else "wall time for the table (s)"
    a.set(xlabel=xlabel, ylabel="mean rotation error (deg)", yscale="log")
    b.set(xlabel=xlabel, ylabel="mean translation error (m)", yscale="log")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    b.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_final_errors(records: list[TrialRecord], path: Path) -> None:
    labels = list(dict.fromkeys(r.label for r in records))
    rot = [np.concatenate([r.final_rot_deg for r in records if r.label == l]) for l in labels]
    trans = [np.concatenate([r.final_trans_m for r in records if r.label == l]) for l in labels]
    fig = new_figure(figsize=(max(6, 1.2 * len(labels) + 4), 3.6))
    a, b = fig.subplots(1, 2)
    a.boxplot([np.maximum(x, 1e-6) for x in rot])
    b.boxplot([np.maximum(x, 1e-7) for x in trans])
    a.set(ylabel="final rotation error (deg)", yscale="log")
    b.set(ylabel="final translation error (m)", yscale="log")
    for ax in (a, b):
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.tick_params(axis="x", rotation=30, labelsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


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
    plot_convergence_frequency(summary, out / "convergence_frequency.png", criterion)
    plot_error_per_iteration(summary, out / "error_per_iteration.png")
    plot_final_errors(records, out / "final_errors.png")
    return doc
