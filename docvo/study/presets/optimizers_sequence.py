"""``optimizers-sequence``: DOC and DOC+ over whole rendered ``street`` and ``room`` sequences (RTE,
RRE, ATE) per optimiser (Adam, Gauss-Newton, Levenberg-Marquardt), each on one level and on a
coarse-to-fine pyramid, from seeded noisy initial poses at the demo's noise and at three times its
random part; writes ``optimizers_sequence.{json,csv,png}``."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.metrics.trajectory import default_segment_lengths, evaluate, path_distances
from docvo.study.presets.settings import PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.report import write_sequence_rows_csv
from docvo.study.intervals import Interval
from docvo.study.sequence_report import compare_rows, sequence_markdown, summarise_sequences
from docvo.study.tables import markdown_table
from docvo.viz.study_plots import plot_sequence_accuracy
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise

#: Optimisers (DOCConfig changes), pyramid depths, scenes and pose-noise models.  The demo's noise
#: (``PoseNoise()``: 5 % scale bias, 0.15 deg and 2 cm per axis and frame) is inside every
#: optimiser's basin; three times its random part probes the basin's edge.
SEQUENCE_OPTIMIZERS: dict[str, dict[str, Any]] = {
    "Adam": {},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
}
SEQUENCE_PYRAMID_LEVELS = (1, 3)
DEFAULT_SCENES = ("street", "room")
SEQUENCE_NOISE: dict[str, dict[str, float]] = {
    "demo noise": {"scale_bias": 0.05, "rotation_deg": 0.15, "translation_m": 0.02},
    "3x noise": {"scale_bias": 0.05, "rotation_deg": 0.45, "translation_m": 0.06},
}

_SHORT_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5)


def sequence_segment_lengths(gt_w_c: np.ndarray) -> tuple[float, ...]:
    """:func:`docvo.metrics.trajectory.default_segment_lengths`, extended to paths under 13 m (a 40-frame room
    walk is about 1.4 m): ``step * (1..8)`` with ``step`` the largest of 0.01, 0.02, 0.05, 0.1, 0.2,
    0.25, 0.5 m such that ``8 step <= 0.6 * path length`` (0.01 m if none)."""
    length = float(path_distances(np.asarray(gt_w_c, dtype=np.float64))[-1])
    if 8 * 1.0 <= 0.6 * length:
        return default_segment_lengths(gt_w_c)
    fitting = [st for st in _SHORT_STEPS if 8 * st <= 0.6 * length]
    step = fitting[-1] if fitting else _SHORT_STEPS[0]
    return tuple(round(step * k, 6) for k in range(1, 9))


def row_label(noise: str, method: str, optimizer: str | None, levels: int | None) -> str:
    """A row of one scene's table, e.g. ``demo noise: DOC Gauss-Newton, 3 levels``."""
    if method == "none":
        return f"{noise}: initial poses"
    return f"{noise}: {method.upper()} {optimizer}, {levels} level{'s' if levels != 1 else ''}"


def pyramid_levels(size: tuple[int, int]) -> list[int]:
    """:data:`SEQUENCE_PYRAMID_LEVELS`, each capped at the most that fit an image of ``size`` (W, H)."""
    W, H = size
    return sorted({min(n, max_pyramid_levels(H, W)) for n in SEQUENCE_PYRAMID_LEVELS})


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One (scene, seed) cell: every noise model, method, optimiser and pyramid depth on one rendered
    ``s.sequence_frames``-frame sequence with the renderer's exact depth and explainability, every
    run of a noise model from the same initial poses (seeded by the cell)."""
    scene = replace(scene, frames=s.sequence_frames)
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = sequence_segment_lengths(gt)
    depth = GroundTruthDepth(seq)
    rows: dict[str, dict[str, Any]] = {}
    seconds: dict[str, float] = {}
    for noise_name, noise in SEQUENCE_NOISE.items():
        init = NoisyGroundTruthPoses(gt, PoseNoise(**noise), seed=scene.seed)
        base = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()
        rows[row_label(noise_name, "none", None, None)] = {**base, "noise": noise_name, "method": "none", "optimizer": None, "levels": None, "fell_back": 0}
        for method in ("doc", "doc+"):
            for opt_name, changes in SEQUENCE_OPTIMIZERS.items():
                for lv in pyramid_levels(scene.size):
                    cfg = replace(DOCConfig(), **changes, pyramid_levels=lv)
                    t0 = time.perf_counter()
                    result = run_sequence(seq, method, depth, init, cfg, progress=False)
                    label = row_label(noise_name, method, opt_name, lv)
                    seconds[label] = time.perf_counter() - t0
                    rows[label] = {**evaluate(gt, result.poses, lengths, "se3").to_dict(), "noise": noise_name, "method": method,
                                   "optimizer": cfg.optimizer, "levels": lv, "fell_back": int(result.fell_back.sum())}
    return {"rows": rows, "seconds": seconds, "segment_lengths": list(lengths), "scene": {**asdict(scene), "size": list(scene.size)}}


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
