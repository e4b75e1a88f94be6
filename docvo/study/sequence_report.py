"""Outputs of the whole-sequence presets (``ablation``, ``optimizers-sequence``) over a campaign:
every row's RTE, RRE and ATE as the mean over cells with its 95 % t interval, and paired
differences between rows by cell (lower is better for every metric, so a positive oriented
difference means the treatment row is better)."""

from __future__ import annotations

from typing import Any, Sequence

from docvo.study.intervals import Interval, paired_difference, t_interval
from docvo.study.tables import markdown_table, verdict_lines

#: The sequence metrics: name -> (label, format).
SEQUENCE_METRICS: dict[str, tuple[str, str]] = {
    "rte_percent": ("RTE (%)", ".3g"),
    "rre_deg_per_100m": ("RRE (deg/100 m)", ".3g"),
    "ate_rmse_m": ("ATE (m)", ".3g"),
}


def metric_value(row: dict[str, Any], metric: str) -> float:
    """``metric`` of an evaluation's ``to_dict()`` (ATE: its RMSE)."""
    if metric == "ate_rmse_m":
        return float(row["ate"]["rmse"])
    return float(row[metric])


def summarise_sequences(cells: Sequence[tuple[str, dict[str, dict[str, Any]]]]) -> dict[str, Any]:
    """``[(cell key, {row label: evaluation dict})]`` -> per row: the per-cell metrics and their mean
    with its t interval over cells (one scene: no strata).  Every cell must have the same rows."""
    if not cells:
        raise ValueError("summarise_sequences: no cells")
    labels = list(cells[0][1])
    for key, rows in cells:
        if list(rows) != labels:
            raise ValueError(f"cell {key} has rows {list(rows)}, expected {labels}")
    out: dict[str, Any] = {}
    for label in labels:
        per_cell = {key: {m: metric_value(rows[label], m) for m in SEQUENCE_METRICS} for key, rows in cells}
        out[label] = {
            "metrics": {m: t_interval([v[m] for v in per_cell.values()]).to_dict() for m in SEQUENCE_METRICS},
            "cells": per_cell,
        }
    return out


def compare_rows(summary: dict[str, Any], pairs: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """For each ``(treatment, baseline)`` and metric: the paired difference by cell, oriented so that
    positive = the treatment is better (lower)."""
    out = []
    for treatment, baseline in pairs:
        for m in SEQUENCE_METRICS:
            t = [v[m] for v in summary[treatment]["cells"].values()]
            b = [v[m] for v in summary[baseline]["cells"].values()]
            # lower is better: baseline - treatment, positive when the treatment is better
            out.append({"treatment": treatment, "baseline": baseline, "metric": m, "difference": paired_difference(b, t).to_dict()})
    return out


def cell_values(summary: dict[str, Any], metric: str) -> dict[str, list[float]]:
    """``row -> [metric per cell]`` (for :func:`docvo.study.verdicts.claim_tests`)."""
    return {label: [v[metric] for v in s["cells"].values()] for label, s in summary.items()}


def sequence_markdown(summary: dict[str, Any], cells: Sequence[str], title: str = "") -> str:
    """Each row's mean metrics with their intervals, as a Markdown table."""
    head = ["row"] + [f"{name}, mean over {len(cells)} cells (95 % t)" for name, _ in SEQUENCE_METRICS.values()]
    rows = [[label] + [Interval.from_dict(s["metrics"][m]).format(fmt) for m, (_, fmt) in SEQUENCE_METRICS.items()]
            for label, s in summary.items()]
    return (f"{title}\n\n" if title else "") + f"Cells: {', '.join(cells)}.\n\n" + markdown_table(head, rows)


def per_scene_lines(per_scene: dict[str, Any]) -> list[str]:
    """The lines ``docvo study`` prints for a whole-sequence preset: per scene, each row's mean RTE
    and ATE over the cells with their t intervals, then the scene's verdicts (if any)."""
    lines = []
    for scene, v in per_scene.items():
        lines.append(f"{scene}: mean over {len(v['cells'])} cells (95 % t):")
        for label, r in v["rows"].items():
            lines.append(f"  {label:<44} RTE {Interval.from_dict(r['metrics']['rte_percent']).format('.3g', unit=' %')}  "
                         f"ATE {Interval.from_dict(r['metrics']['ate_rmse_m']).format('.3g', unit=' m')}")
        lines += verdict_lines(v.get("verdicts", []), indent="  ")
    return lines
