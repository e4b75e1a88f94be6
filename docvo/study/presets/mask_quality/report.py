"""The ``mask-quality`` report: per scene variant, every mask's precision and recall and every
phenomenon's share as means over cells with t intervals (``mask_quality.{json,md,png}``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import t_interval
from docvo.study.mask_scoring import D_MAX_M, d_max_tag, rates
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table
from docvo.viz.study_plots import plot_mask_quality

#: Rows of the tables: mask key -> (label, what it is measured against, short label of the figure).
MASKS: dict[str, tuple[str, str, str]] = {
    **{f"occlusion_{form}_{d_max_tag(d)}": (f"occlusion, {form}, " + (dm := "no d_m" if not np.isfinite(d) else f"d_m = {d:g} m"), "occluded",
                                            f"M_o {form}, {dm}")
       for form in ("printed", "compensated") for d in D_MAX_M},
    "truncation_vs_unexplainable": ("truncation M_std", "unexplainable", "M_std vs unexplainable"),
    "truncation_vs_unexplainable_or_occluded": ("truncation M_std", "unexplainable or occluded", "M_std vs unexplainable or occluded"),
    "explainability_shipped": ("Depth-CNN explainability < 0.5 (shipped)", "unexplainable", "Depth-CNN M_e < 0.5 vs unexplainable"),
}
SHARE_LABELS = {
    "occluded": "occluded", **{f"occluded_within_{d_max_tag(d)}": f"occluded within {d:g} m" for d in D_MAX_M if np.isfinite(d)},
    "dynamic": "dynamic", "glossy": "glossy (static, non-Lambertian)",
}



def _interval(values: list[float]) -> dict[str, Any]:
    finite = [v for v in values if np.isfinite(v)]
    if not finite:
        return {"estimate": None, "low": None, "high": None, "n": 0, "cells_defined": 0, "cells": len(values)}
    return {**t_interval(finite).to_dict(), "cells_defined": len(finite), "cells": len(values)}


def summarise(done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Per scene (variant): per mask, the per-cell precision and recall and their means with
    intervals (cells where a rate is undefined left out and counted); per phenomenon, the per-cell
    mean share and its interval."""
    out: dict[str, Any] = {}
    for name in dict.fromkeys(sc.scene for sc, _ in done):
        cells = [(sc, c) for sc, c in done if sc.scene == name]
        masks = {}
        for key in MASKS:
            per_cell = [rates(c["counts"][key]) for _, c in cells if key in c["counts"]]
            if not per_cell:
                continue
            masks[key] = {"precision": _interval([r["precision"] for r in per_cell]), "recall": _interval([r["recall"] for r in per_cell]),
                          "flagged": sum(c["counts"][key]["flagged"] for _, c in cells), "truth": sum(c["counts"][key]["truth"] for _, c in cells)}
        shares = {k: _interval([float(np.mean([f[k] for f in c["shares"]])) for _, c in cells]) for k in SHARE_LABELS}
        separation = {}
        for net in dict.fromkeys(n for _, c in cells for n in c.get("separation", {})):
            separation[net] = {k: _interval([_nanmean([f[k] for f in c["separation"][net]]) for _, c in cells])
                               for k in ("auc", "mean_unexplainable", "mean_explainable")}
        out[name] = {"cells": [sc.key for sc, _ in cells], "masks": masks, "shares": shares, "separation": separation}
    return out


def _nanmean(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def _fmt(iv: dict[str, Any], percent: bool = True) -> str:
    if iv["estimate"] is None:
        return "-"
    f = (lambda v: f"{100 * v:.1f}") if percent else (lambda v: f"{v:.3g}")
    text = f"{f(iv['estimate'])} [{f(iv['low'])}, {f(iv['high'])}]" if iv["low"] is not None else f(iv["estimate"])
    if iv["cells_defined"] < iv["cells"]:
        text += f" ({iv['cells_defined']} of {iv['cells']} cells)"
    return text


def overview_markdown(summary: dict[str, Any]) -> str:
    """Every mask (rows) on every variant (columns): ``precision / recall`` in %, means over cells."""
    names = list(summary)
    pct = lambda iv: "-" if iv["estimate"] is None else f"{100 * iv['estimate']:.0f}"  # noqa: E731
    rows = []
    for key, (label, against, _) in MASKS.items():
        if not any(key in summary[n]["masks"] for n in names):
            continue
        cells = [f"{pct(summary[n]['masks'][key]['precision'])} / {pct(summary[n]['masks'][key]['recall'])}" if key in summary[n]["masks"] else "-"
                 for n in names]
        rows.append([f"{label} (vs {against})"] + cells)
    head = ["mask: precision / recall, % (mean over cells)"] + [f"{n} ({len(summary[n]['cells'])})" for n in names]
    return markdown_table(head, rows)


def markdown(summary: dict[str, Any]) -> str:
    """One table of phenomenon shares (variants as columns) and one precision/recall table per variant."""
    names = list(summary)
    n = {name: len(summary[name]["cells"]) for name in names}
    head = ["share of pixels, % (mean over cells, 95 % t interval)"] + [f"{name} ({n[name]} cells)" for name in names]
    rows = [[label] + [_fmt(summary[name]["shares"][k]) for name in names] for k, label in SHARE_LABELS.items()]
    text = "Phenomena present (share of each frame's pixels, mean over frames, then over cells):\n\n" + markdown_table(head, rows) + "\n"
    text += "\nOverview (the per-variant tables below give the intervals):\n\n" + overview_markdown(summary) + "\n"
    for name in names:
        masks = summary[name]["masks"]
        rows = [[MASKS[k][0], MASKS[k][1], _fmt(m["precision"]), _fmt(m["recall"]), f"{m['flagged']} / {m['truth']}"] for k, m in masks.items()]
        text += (f"\n**{name}** ({n[name]} cells): precision and recall (%, mean over cells, 95 % t interval)\n\n"
                 + markdown_table(["mask (flags what it removes)", "against exact", "precision", "recall", "flagged / true pixels, all cells"], rows) + "\n")
    nets = list(dict.fromkeys(net for name in names for net in summary[name]["separation"]))
    for net in nets:
        head = [f"Depth-CNN explainability ({net}), mean over cells (95 % t interval)"] + [f"{name}" for name in names]
        labels = {"auc": "ROC area, unexplainable vs explainable pixels (0.5 = chance)", "mean_unexplainable": "mean M_e on unexplainable pixels",
                  "mean_explainable": "mean M_e on explainable pixels"}
        rows = [[label] + [_fmt(summary[name]["separation"][net][k], percent=False) if net in summary[name]["separation"] else "-" for name in names]
                for k, label in labels.items()]
        text += "\nWhatever the threshold, how well the network's explainability separates the exact unexplainable pixels:\n\n" + markdown_table(head, rows) + "\n"
    return text


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """``mask_quality.json`` (per-cell counts, summary), ``mask_quality.md`` and ``mask_quality.png``."""
    summary = summarise(done)
    doc = {"preset": "mask-quality", "settings": settings_record(s), "cells": [sc.key for sc, _ in done],
           "checkpoint": next((c["checkpoint"] for _, c in done if c["checkpoint"]), None),
           "per_cell": {sc.key: {"counts": c["counts"], "frames": c["frames"]} for sc, c in done}, "variants": summary}
    prepare_output_dir(out)
    write_json_atomic(out / "mask_quality.json", doc)
    write_bytes_atomic(out / "mask_quality.md", ("# mask quality against the exact masks\n\n" + markdown(summary)).encode())
    plot_mask_quality(summary, {k: v[2] for k, v in MASKS.items()}, out / "mask_quality.png")
    return doc


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per variant, the share of pixels of each phenomenon, then every
    mask's precision and recall (means over cells)."""
    lines = []
    for scene, v in doc["variants"].items():
        shares = ", ".join(f"{k.replace('_', ' ')} {100 * v['shares'][k]['estimate']:.2f} %"
                           for k in ("occluded", "occluded_within_dm5", "dynamic", "glossy"))
        lines.append(f"{scene} ({len(v['cells'])} cells): pixels {shares}")
        for key, m in v["masks"].items():
            p_, r_ = m["precision"]["estimate"], m["recall"]["estimate"]
            lines.append(f"  {key:<42} precision {'-' if p_ is None else f'{100 * p_:.1f} %':>8}  "
                         f"recall {'-' if r_ is None else f'{100 * r_:.1f} %':>8}")
    return lines
