"""Figures of the convergence studies (:mod:`docvo.study`), drawn from their plain summaries.

Every function takes the dictionaries a study writes to JSON (or arrays), never study objects, and
saves one PNG atomically (:mod:`docvo.viz.figures`): frequency of convergence against perturbation
size, mean error per iteration (or against wall time), final-error distributions, the learning-rate
choice, and whole-sequence accuracy per optimiser.
"""

from __future__ import annotations

import os
from typing import Any, Mapping

import numpy as np

from docvo.viz.figures import new_figure, save_figure

def plot_convergence_frequency(summary: Mapping[str, Any], path: str | os.PathLike[str], success_rot_deg: float, success_trans_m: float) -> None:
    """Frequency of convergence against perturbation magnitude: one panel per perturbation kind, one
    line per configuration of ``summary`` (:func:`docvo.study.report.summarise`); the title states
    the success thresholds."""
    # summaries list their rows kind by kind in the table's order (rotation, translation, combined)
    kinds = list(dict.fromkeys(r["kind"] for s in summary.values() for r in s["by_magnitude"]))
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
    fig.suptitle(f"success: rotation < {success_rot_deg} deg and translation < {success_trans_m} m", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_error_per_iteration(summary: Mapping[str, Any], path: str | os.PathLike[str], against: str = "iteration") -> None:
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


def plot_final_errors(final_errors: Mapping[str, tuple[np.ndarray, np.ndarray]], path: str | os.PathLike[str]) -> None:
    """Box plots of the final rotation (deg) and translation (m) errors, ``label -> (rot (n,), trans (n,))``,
    one box per configuration (floored at 1e-6 deg and 1e-7 m for the log axis)."""
    labels = list(final_errors)
    rot = [final_errors[l][0] for l in labels]
    trans = [final_errors[l][1] for l in labels]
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


def plot_learning_rate_choice(path: str | os.PathLike[str], choice: Mapping[str, Any]) -> None:
    """Success rate and median final rotation error against the Adam rate (``choice`` of
    :func:`docvo.study.presets.learning_rate.choose_learning_rate`), the chosen rate dotted."""
    lrs = [float(k) for k in choice["per_rate"]]
    rates = [v["success_rate"] for v in choice["per_rate"].values()]
    errs = [v["median_final_rot_deg"] for v in choice["per_rate"].values()]
    fig = new_figure(figsize=(5.5, 3.4))
    a = fig.subplots()
    a.plot(lrs, rates, "o-", color="C0")
    a.set(xscale="log", xlabel="Adam learning rate", ylabel="frequency of convergence", ylim=(-0.03, 1.03))
    b = a.twinx()
    b.plot(lrs, errs, "s--", color="C1")
    b.set(yscale="log", ylabel="median final rotation error (deg)")
    a.axvline(choice["chosen_lr"], color="k", lw=0.8, ls=":")
    a.set_title(f"chosen lr = {choice['chosen_lr']:g}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_sequence_accuracy(rows: Mapping[str, Mapping[str, Any]], path: str | os.PathLike[str]) -> None:
    """RTE (%) and ATE (m) per configuration: one panel per (scene, noise) and metric, one bar group
    per method and optimiser, pyramid depths side by side, the initial poses as a dashed line."""
    groups = list(dict.fromkeys((r["scene"], r["noise"]) for r in rows.values()))
    opts = list(dict.fromkeys(r["optimizer"] for r in rows.values() if r["method"] != "none"))
    levels = sorted({r["levels"] for r in rows.values() if r["method"] != "none"})
    names = {"adam": "Adam", "gauss-newton": "GN", "levenberg-marquardt": "LM"}
    fig = new_figure(figsize=(4.6 * len(groups), 6.2))
    axes = fig.subplots(2, len(groups), squeeze=False)
    width = 0.8 / max(len(levels), 1)
    for col, (scene, noise) in enumerate(groups):
        sel = [r for r in rows.values() if r["scene"] == scene and r["noise"] == noise]
        base = next(r for r in sel if r["method"] == "none")
        ticks = [(m, o) for m in ("doc", "doc+") for o in opts]
        for row_i, (metric, label) in enumerate(((lambda r: r["rte_percent"], "RTE (%)"), (lambda r: r["ate"]["rmse"], "ATE RMSE (m)"))):
            ax = axes[row_i][col]
            for k, lv in enumerate(levels):
                vals = [next((metric(r) for r in sel if r["method"] == m and r["optimizer"] == o and r["levels"] == lv), np.nan) for m, o in ticks]
                ax.bar(np.arange(len(ticks)) + (k - (len(levels) - 1) / 2) * width, vals, width, label=f"{lv} level{'s' if lv != 1 else ''}", color=f"C{k}")
            ax.axhline(metric(base), color="k", ls="--", lw=0.8, label="initial poses")
            ax.set_xticks(range(len(ticks)), [f"{m.upper()}\n{names.get(o, o)}" for m, o in ticks], fontsize=7)
            ax.set(ylabel=label, yscale="log")
            ax.set_title(f"{scene}, {noise}", fontsize=9)
            ax.grid(alpha=0.3, axis="y")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
