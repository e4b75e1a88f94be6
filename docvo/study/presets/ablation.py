"""``ablation``: the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE) per
(scene, seed) cell, each row's mean over cells with its interval, and the paper's four claims
judged by the rule of :mod:`docvo.study.verdicts` on the paired differences by cell."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.metrics.trajectory import default_segment_lengths, evaluate
from docvo.study.presets.settings import PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.sequence_report import SEQUENCE_METRICS, cell_values, compare_rows, sequence_markdown, summarise_sequences
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, judge
from docvo.viz.study_plots import plot_paired_differences
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses

DEFAULT_SCENES = ("street",)

#: Table III's rows: label -> (method, DOCConfig changes).
ABLATION_ROWS: dict[str, tuple[str, dict[str, Any]]] = {
    "(a) DOC w/o mask": ("doc", dict(occlusion_mask=False, explainability_mask=False)),
    "(b) w/ explainability mask": ("doc", dict(occlusion_mask=False)),
    "(c) w/ occlusion mask": ("doc", dict(explainability_mask=False)),
    "(d) DOC w/o truncation": ("doc", dict(loss="l1")),
    "(e) DOC w/ SSIM": ("doc", dict(loss="ssim")),
    "(f) DOC": ("doc", dict()),
    "(g) DOC+ w/ SSIM": ("doc+", dict(loss="ssim")),
    "(h) DOC+": ("doc+", dict()),
}
REFERENCE = "(f) DOC"

#: Margins of "no effect" / "about as good", per metric: about 5 % of row (f) on a 40-frame street
#: at 208x64 (RTE about 1 %, RRE about 3 deg/100 m, ATE about 0.06 m).
MARGINS = {"rte_percent": 0.05, "rre_deg_per_100m": 0.15, "ate_rmse_m": 0.003}

_CLAIMS = (
    ("masks help", "masks help", REFERENCE, "(a) DOC w/o mask", "improves"),
    ("truncation helps", "truncation helps", REFERENCE, "(d) DOC w/o truncation", "improves"),
    ("SSIM about as good", "SSIM is about as good as truncated L1", "(e) DOC w/ SSIM", REFERENCE, "equivalent"),
    ("three frames beat two", "three frames (DOC+) beat two (DOC)", "(h) DOC+", REFERENCE, "improves"),
)
#: The paper's four claims on every sequence metric (lower is better).
CLAIMS = tuple(
    Claim(name=name, statement=statement, metric=m, treatment=t, baseline=b, better="lower", kind=kind, margin=MARGINS[m])
    for name, statement, t, b, kind in _CLAIMS for m in SEQUENCE_METRICS
)


def scene_for(scene: StudyScene, frames: int) -> StudyScene:
    """The cell's sequence: ``frames`` long; a street gets 4 moving cars unless told otherwise."""
    params = scene.scene_params or ({"n_moving_cars": 4} if scene.scene == "street" else {})
    return replace(scene, frames=frames, scene_params=params)


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every row from the same seeded noisy initial poses, with the renderer's exact depth
    and explainability."""
    scene = scene_for(scene, s.sequence_frames)
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = default_segment_lengths(gt)
    init = NoisyGroundTruthPoses(gt, seed=scene.seed)
    depth = GroundTruthDepth(seq)
    rows = {"initial poses": evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()}
    for label, (method, fields) in ABLATION_ROWS.items():
        result = run_sequence(seq, method, depth, init, replace(DOCConfig(), **fields), progress=False)
        rows[label] = evaluate(gt, result.poses, lengths, "se3").to_dict()
    return {"rows": rows, "segment_lengths": list(lengths), "scene": {**asdict(scene), "size": list(scene.size)}}


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """``ablation.json`` (per-cell rows, means with intervals, paired differences against (f),
    verdicts), ``ablation.md`` and ``ablation_differences.png``."""
    summary = summarise_sequences([(sc.key, c["rows"]) for sc, c in done])
    comparisons = compare_rows(summary, [(label, REFERENCE) for label in summary if label != REFERENCE])
    verdicts = [{**judge(c, cell_values(summary, c.metric)), "unit": ""} for c in CLAIMS]
    cells = [sc.key for sc, _ in done]
    doc = {"preset": "ablation", "settings": settings_record(s), "cells": cells, "reference": REFERENCE,
           "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done}, "scenes": {sc.key: c["scene"] for sc, c in done},
           "rows": summary, "comparisons": comparisons, "verdicts": verdicts, "verdict_rule": RULE, "margins": MARGINS}
    prepare_output_dir(out)
    write_json_atomic(out / "ablation.json", doc)
    text = sequence_markdown(summary, cells, "ablation (Table III)") + "\n" + markdown_table(*verdict_rows(verdicts)) + f"\nRule: {RULE}\n"
    write_bytes_atomic(out / "ablation.md", text.encode())
    rte = [c for c in comparisons if c["metric"] == "rte_percent" and c["treatment"] != "initial poses"]
    plot_paired_differences(rte, out / "ablation_differences.png", f"RTE improvement over {REFERENCE} (points), per cell")
    return doc
