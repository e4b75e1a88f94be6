"""The ``ablation`` report: per scene (variant), each row's mean over cells with its t interval and
its paired difference against row (f) (descriptive), and the verdicts on the claims of
:data:`CLAIMS`, judged as one family over claims x scenes (``ablation.{json,md}``,
``ablation_differences.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval
from docvo.study.presets.ablation.cell import ROWS
from docvo.study.seeds import is_confirmatory
from docvo.study.sequence_report import SEQUENCE_METRICS, cell_values, compare_rows, per_scene_lines, sequence_markdown, summarise_sequences
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import METRIC_LABELS, markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, ClaimTest, claim_tests, judge_family
from docvo.viz.study_plots import plot_paired_differences

#: The row every other is compared with.
REFERENCE = "(f) DOC"

#: Margins of every claim, absolute, in each metric's units: the smallest change of a 40-frame
#: street run that counts, fixed before any confirmatory run (they are the fixed margins this
#: ablation had before commit 48053ed made them 5 % of the observed row (f), a margin drawn from
#: the data it judged).  RTE in points of %: 0.05 points is 4-5 % of row (f)'s 1.1-1.4 % RTE.
RTE_MARGIN = 0.05
#: RRE in deg/100 m: 3 % of row (f)'s 4.9-6.9 deg/100 m.
RRE_MARGIN = 0.15
#: ATE in m: 3 mm over a 150 m street, 4-5 % of row (f)'s 6-12 cm.
ATE_MARGIN = 0.003


def _on_every_metric(primary: Claim) -> tuple[Claim, ...]:
    """``primary`` (on RTE) with its secondary tests on RRE and ATE at their margins."""
    return primary, primary.on("rre_deg_per_100m", RRE_MARGIN), primary.on("ate_rmse_m", ATE_MARGIN)


#: The paper's four Table III claims and the d_m finding, each decided on RTE (primary) with RRE
#: and ATE secondary; every claim is tested on every scene of the campaign, all in one family.
CLAIMS: tuple[Claim, ...] = (
    *_on_every_metric(Claim("masks help", "masks help (Table III: (a) -> (f))", "rte_percent", REFERENCE, "(a) DOC w/o mask", "lower",
                            margin=RTE_MARGIN)),
    *_on_every_metric(Claim("truncation helps", "truncation helps (Table III: (d) -> (f))", "rte_percent", REFERENCE,
                            "(d) DOC w/o truncation", "lower", margin=RTE_MARGIN)),
    # "About as good": SSIM must not be worse by the margin; SSIM better reads "holds, better".
    *_on_every_metric(Claim("SSIM about as good", "SSIM is about as good as truncated L1 (Table III: (e) vs (f))", "rte_percent",
                            "(e) DOC w/ SSIM", REFERENCE, "lower", kind="non-inferiority", margin=RTE_MARGIN)),
    *_on_every_metric(Claim("three frames beat two", "three frames (DOC+) beat two (DOC) (Table III: (f) -> (h))", "rte_percent",
                            "(h) DOC+", REFERENCE, "lower", margin=RTE_MARGIN)),
    # Post hoc: "no d_m is best" was the best of four d_m settings on seeds 5-20, picked after the
    # fact; declared here as a claim of its own, to be confirmed on fresh (confirmatory) seeds.
    *_on_every_metric(Claim("dropping d_m beats d_m = 5 m", "dropping d_m beats d_m = 5 m (row (f); post-hoc finding of seeds 5-20)",
                            "rte_percent", "(f) no d_m", REFERENCE, "lower", margin=RTE_MARGIN)),
)


def claim_family(summaries: dict[str, dict[str, Any]]) -> list[ClaimTest]:
    """Every claim of :data:`CLAIMS` on every scene of ``summaries`` (scene -> the
    :func:`summarise_sequences` of its cells), scene by scene, in :data:`CLAIMS`' order."""
    return [t for scene, summary in summaries.items() for c in CLAIMS
            for t in claim_tests([c], cell_values(summary, c.metric), where=scene)]


def overview_markdown(verdicts: list[dict[str, Any]], cells: dict[str, int]) -> str:
    """The verdict of every claim (rows) on every scene (columns): the primary (RTE) verdict in bold
    with its Holm-adjusted p, the secondary ones (RRE, ATE, Benjamini-Hochberg) below in small type."""
    names = list(cells)
    head = ["claim (paper)"] + [f"{n} ({cells[n]} cells)" for n in names]
    short = {"rte_percent": "RTE", "rre_deg_per_100m": "RRE", "ate_rmse_m": "ATE"}
    rows = []
    for claim in dict.fromkeys(c.name for c in CLAIMS):
        entries = []
        for n in names:
            found = [v for v in verdicts if v["claim"] == claim and v["where"] == n]
            primary = next(v for v in found if v["role"] == "primary")
            minor = "; ".join(f"{short[v['metric']]}: {v['verdict']} (p {v['p_adjusted']:.2g})" for v in found if v["role"] == "secondary")
            entries.append(f"**{short[primary['metric']]}: {primary['verdict']}** (p {primary['p_adjusted']:.2g})<br><sub>{minor}</sub>")
        rows.append([primary["statement"]] + entries)
    return markdown_table(head, rows)


def differences_markdown(comparisons: list[dict[str, Any]]) -> str:
    """Each row's paired difference against row (f) on every metric (descriptive: no verdict)."""
    rows: dict[str, dict[str, str]] = {}
    for c in comparisons:
        rows.setdefault(c["treatment"], {})[c["metric"]] = Interval.from_dict(c["difference"]).format("+.3g")
    head = ["row"] + [f"{METRIC_LABELS[m]}, {REFERENCE} minus row (95 % t)" for m in SEQUENCE_METRICS]
    return markdown_table(head, [[label] + [v[m] for m in SEQUENCE_METRICS] for label, v in rows.items()])


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """``ablation.json`` (per scene: per-cell rows, means with intervals, paired differences against
    (f); the claims and the family's verdicts), ``ablation.md`` (the verdict overview, the verdict
    table, then each scene's tables) and ``ablation_differences.png`` (RTE differences against (f),
    one panel per scene, the RTE margin shaded)."""
    names = list(dict.fromkeys(sc.scene for sc, _ in done))
    cells = {n: [sc.key for sc, _ in done if sc.scene == n] for n in names}
    summaries = {n: summarise_sequences([(sc.key, c["rows"]) for sc, c in done if sc.scene == n]) for n in names}
    per_scene = {n: {"cells": cells[n], "rows": summaries[n],
                     "comparisons": compare_rows(summaries[n], [(label, REFERENCE) for label in summaries[n] if label != REFERENCE])}
                 for n in names}
    confirmatory = is_confirmatory(sc.seed for sc, _ in done)
    verdicts = judge_family(claim_family(summaries), confirmatory)
    doc = {"preset": "ablation", "settings": settings_record(s), "cells": [sc.key for sc, _ in done], "reference": REFERENCE,
           "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done}, "scenes": {sc.key: c["scene"] for sc, c in done},
           "per_scene": per_scene, "claims": [vars(c) for c in CLAIMS], "confirmatory": confirmatory, "verdicts": verdicts,
           "verdict_rule": RULE}
    prepare_output_dir(out)
    write_json_atomic(out / "ablation.json", doc)
    status = ("confirmatory (every seed 1000 and up)" if confirmatory
              else "exploratory (seeds below the confirmatory range 1000 and up: a finding to confirm, not a verdict)")
    text = (f"# ablation (Table III)\n\nVerdicts per claim and scene, {status}; one family of {len(verdicts)} tests "
            f"(primary: RTE, margin {RTE_MARGIN} points, Holm; secondary: RRE {RRE_MARGIN} deg/100 m and ATE {ATE_MARGIN} m, "
            "Benjamini-Hochberg):\n\n"
            + overview_markdown(verdicts, {n: len(c) for n, c in cells.items()}) + f"\n\nRule: {RULE}\n\n"
            + markdown_table(*verdict_rows(verdicts)))
    for n, r in per_scene.items():
        text += ("\n" + sequence_markdown(r["rows"], r["cells"], f"## {n}") + f"\n\nPaired differences against {REFERENCE} "
                 "by cell (positive = the row is better; descriptive):\n\n" + differences_markdown(r["comparisons"]))
    write_bytes_atomic(out / "ablation.md", text.encode())
    rte = {n: [c for c in r["comparisons"] if c["metric"] == "rte_percent" and c["treatment"] != "initial poses"] for n, r in per_scene.items()}
    plot_paired_differences(rte, out / "ablation_differences.png", f"RTE improvement over {REFERENCE} (points), paired by cell",
                            families={label: method for label, (method, _) in ROWS.items()}, margin=RTE_MARGIN)
    return doc


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per scene, each row's mean RTE and ATE, then that scene's verdicts."""
    return per_scene_lines({n: {**v, "verdicts": [d for d in doc["verdicts"] if d["where"] == n]} for n, v in doc["per_scene"].items()})
