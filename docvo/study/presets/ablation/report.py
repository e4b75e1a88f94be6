"""The ``ablation`` report: per scene, each row's mean over cells with its interval, the paired
differences against row (f) and the verdicts on the paper's four claims (``ablation.{json,md}``,
``ablation_differences.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.presets.ablation.cell import ROWS
from docvo.study.sequence_report import SEQUENCE_METRICS, cell_values, compare_rows, per_scene_lines, sequence_markdown, summarise_sequences
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, judge
from docvo.viz.study_plots import plot_paired_differences

#: The row every other is compared with.
REFERENCE = "(f) DOC"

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


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per scene, each row's mean RTE and ATE, then the verdicts."""
    return per_scene_lines(doc["per_scene"])
