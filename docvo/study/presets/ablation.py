"""``ablation``: the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE) per
(scene, seed) cell, plus a ``d_m`` sweep of row (f); per scene (or scene variant, :mod:`sim.variants`)
each row's mean over cells with its interval, and the paper's four claims judged by the rule of
:mod:`docvo.study.verdicts` on the paired differences by cell."""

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

#: The street as before (with 4 moving cars), and the variants with near occluders and with traffic.
DEFAULT_SCENES = ("street", "street-occluders", "street-traffic")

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
#: The d_m sweep: row (f) with other occlusion distances (the paper's is 5 m).
DM_ROWS: dict[str, tuple[str, dict[str, Any]]] = {
    "(f) d_m = 2 m": ("doc", dict(d_max=2.0)),
    "(f) d_m = 10 m": ("doc", dict(d_max=10.0)),
    "(f) no d_m": ("doc", dict(d_max=float("inf"))),
}
ROWS = {**ABLATION_ROWS, **DM_ROWS}

#: "No effect" / "about as good" margin of a claim: this share of row (f)'s mean on the same scene
#: and metric (on the street about 0.06 points of RTE, 0.25 deg/100 m of RRE, 3 mm of ATE).
RELATIVE_MARGIN = 0.05

#: The paper's four claims: (name, statement, treatment, baseline, kind); each judged on every metric.
CLAIM_ROWS = (
    ("masks help", "masks help", REFERENCE, "(a) DOC w/o mask", "improves"),
    ("truncation helps", "truncation helps", REFERENCE, "(d) DOC w/o truncation", "improves"),
    ("SSIM about as good", "SSIM is about as good as truncated L1", "(e) DOC w/ SSIM", REFERENCE, "equivalent"),
    ("three frames beat two", "three frames (DOC+) beat two (DOC)", "(h) DOC+", REFERENCE, "improves"),
)


def claims(summary: dict[str, Any]) -> tuple[Claim, ...]:
    """The four claims on every metric (lower is better), each with its margin from ``summary``'s
    row (f) (:data:`RELATIVE_MARGIN`)."""
    return tuple(
        Claim(name=name, statement=statement, metric=m, treatment=t, baseline=b, better="lower", kind=kind,
              margin=float(f"{RELATIVE_MARGIN * abs(summary[REFERENCE]['metrics'][m]['estimate']):.2g}"))
        for name, statement, t, b, kind in CLAIM_ROWS for m in SEQUENCE_METRICS
    )


def scene_for(scene: StudyScene, frames: int) -> StudyScene:
    """The cell's sequence: ``frames`` long; the plain street gets 4 moving cars unless told
    otherwise (a variant keeps its own parameters)."""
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
    for label, (method, fields) in ROWS.items():
        result = run_sequence(seq, method, depth, init, replace(DOCConfig(), **fields), progress=False)
        rows[label] = evaluate(gt, result.poses, lengths, "se3").to_dict()
    return {"rows": rows, "segment_lengths": list(lengths), "scene": {**asdict(scene), "size": list(scene.size)}}


def judge_scene(cells: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """One scene's rows (means with intervals), paired comparisons against (f) and verdicts."""
    summary = summarise_sequences([(sc.key, c["rows"]) for sc, c in cells])
    comparisons = compare_rows(summary, [(label, REFERENCE) for label in summary if label != REFERENCE])
    verdicts = [{**judge(c, cell_values(summary, c.metric)), "unit": ""} for c in claims(summary)]
    return {"cells": [sc.key for sc, _ in cells], "rows": summary, "comparisons": comparisons, "verdicts": verdicts}


def overview_markdown(per_scene: dict[str, Any]) -> str:
    """The verdict of every claim per scene, one cell per (claim, scene) listing RTE / RRE / ATE."""
    names = list(per_scene)
    head = ["claim (paper)"] + [f"{n} ({len(per_scene[n]['cells'])} cells): RTE / RRE / ATE" for n in names]
    rows = []
    for claim, statement, *_ in CLAIM_ROWS:
        cells = []
        for n in names:
            v = {d["metric"]: d["verdict"] for d in per_scene[n]["verdicts"] if d["claim"] == claim}
            cells.append(" / ".join(v[m] for m in SEQUENCE_METRICS))
        rows.append([statement] + cells)
    return markdown_table(head, rows)


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """``ablation.json`` (per scene: per-cell rows, means with intervals, paired differences against
    (f), verdicts), ``ablation.md`` (an overview of the verdicts, then each scene's tables) and
    ``ablation_differences.png`` (RTE differences against (f), one panel per scene)."""
    names = list(dict.fromkeys(sc.scene for sc, _ in done))
    per_scene = {n: judge_scene([(sc, c) for sc, c in done if sc.scene == n]) for n in names}
    doc = {"preset": "ablation", "settings": settings_record(s), "cells": [sc.key for sc, _ in done], "reference": REFERENCE,
           "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done}, "scenes": {sc.key: c["scene"] for sc, c in done},
           "per_scene": per_scene, "verdict_rule": RULE, "relative_margin": RELATIVE_MARGIN}
    prepare_output_dir(out)
    write_json_atomic(out / "ablation.json", doc)
    text = "# ablation (Table III)\n\nVerdicts (RTE / RRE / ATE) per scene:\n\n" + overview_markdown(per_scene) + f"\n\nRule: {RULE}\n"
    for n, r in per_scene.items():
        text += "\n" + sequence_markdown(r["rows"], r["cells"], f"## {n}") + "\n\n" + markdown_table(*verdict_rows(r["verdicts"])) + "\n"
    write_bytes_atomic(out / "ablation.md", text.encode())
    rte = {n: [c for c in r["comparisons"] if c["metric"] == "rte_percent" and c["treatment"] != "initial poses"] for n, r in per_scene.items()}
    plot_paired_differences(rte, out / "ablation_differences.png", f"RTE improvement over {REFERENCE} (points), paired by cell",
                            families={label: method for label, (method, _) in ROWS.items()})
    return doc
