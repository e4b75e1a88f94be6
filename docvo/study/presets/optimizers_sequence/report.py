"""The ``optimizers-sequence`` report: per scene, every row's means with intervals and its paired
difference against Adam on one level (``optimizers_sequence.{json,csv,md,png}``, ``timings.json``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE, SEQUENCE_OPTIMIZERS, row_label
from docvo.study.report import write_sequence_rows_csv
from docvo.study.sequence_report import compare_rows, per_scene_lines, sequence_markdown, summarise_sequences
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table
from docvo.viz.study_plots import plot_sequence_accuracy


def overview_markdown(per_scene: dict[str, Any]) -> str:
    """One table: a row per method, optimiser and pyramid depth, a column per (scene, noise), each
    entry the mean RTE and ATE over the scene's cells with their 95 % intervals."""
    columns = [(scene, noise) for scene in per_scene for noise in SEQUENCE_NOISE]
    first = next(iter(per_scene.values()))["rows"]
    keys = list(dict.fromkeys((r["method"], r["optimizer"], r["levels"]) for r in first.values()))
    names = {"adam": "Adam", "gauss-newton": "Gauss-Newton", "levenberg-marquardt": "Levenberg-Marquardt"}
    rows = []
    for method, optimizer, levels in keys:
        label = "initial poses" if method == "none" else f"{method.upper()} {names[optimizer]}, {levels} level{'s' if levels != 1 else ''}"
        entries = []
        for scene, noise in columns:
            r = next(v for v in per_scene[scene]["rows"].values()
                     if (v["noise"], v["method"], v["optimizer"], v["levels"]) == (noise, method, optimizer, levels))
            rte, ate = Interval.from_dict(r["metrics"]["rte_percent"]), Interval.from_dict(r["metrics"]["ate_rmse_m"])
            entries.append(f"{rte.format('.3g')} / {ate.format('.2g')}")
        rows.append([label] + entries)
    n = {scene: len(v["cells"]) for scene, v in per_scene.items()}
    head = ["RTE % / ATE m, mean (95 %)"] + [f"{scene}, {noise} ({n[scene]} seeds)" for scene, noise in columns]
    return markdown_table(head, rows)


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Per scene (pooled over its seeds): every row's means with intervals and the paired
    difference of each row against Adam on one level (same method and noise); writes
    ``optimizers_sequence.{json,csv,md,png}`` and ``timings.json``."""
    scenes = list(dict.fromkeys(sc.scene for sc, _ in done))
    per_scene: dict[str, Any] = {}
    for name in scenes:
        cells = [(sc.key, c["rows"]) for sc, c in done if sc.scene == name]
        summary = summarise_sequences(cells)
        first = cells[0][1]
        for label, row in first.items():
            summary[label].update({k: row[k] for k in ("noise", "method", "optimizer", "levels")})
        pairs = [(label, row_label(r["noise"], r["method"], "Adam", 1)) for label, r in first.items()
                 if r["method"] != "none" and not (r["optimizer"] == "adam" and r["levels"] == 1)]
        per_scene[name] = {"cells": [k for k, _ in cells], "rows": summary, "comparisons": compare_rows(summary, pairs)}
    prepare_output_dir(out)
    write_sequence_rows_csv(out / "optimizers_sequence.csv", [{**r, "scene": sc.scene, "seed": sc.seed} for sc, c in done for r in c["rows"].values()])
    doc = {
        "preset": "optimizers-sequence", "settings": settings_record(s), "cells": [sc.key for sc, _ in done],
        "scenes": {sc.key: c["scene"] for sc, c in done}, "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done},
        "pose_noise": SEQUENCE_NOISE, "optimizers": SEQUENCE_OPTIMIZERS, "depth": "ground truth (with its explainability mask)",
        "alignment": "se3", "per_scene": per_scene,
    }
    write_json_atomic(out / "optimizers_sequence.json", doc)
    write_json_atomic(out / "timings.json", {"cells": {sc.key: c["seconds"] for sc, c in done}})
    text = overview_markdown(per_scene) + "\n" + "\n".join(
        sequence_markdown(v["rows"], v["cells"], f"optimizers-sequence, {name}") for name, v in per_scene.items())
    write_bytes_atomic(out / "optimizers_sequence.md", text.encode())
    plot_sequence_accuracy(per_scene, out / "optimizers_sequence.png")
    return doc


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per scene, each row's mean RTE and ATE over the cells."""
    return per_scene_lines(doc["per_scene"])
