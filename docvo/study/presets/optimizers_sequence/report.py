"""The ``optimizers-sequence`` report: per scene, every row's means with t intervals and its paired
difference against Adam on one level (descriptive), and the verdicts on the README's findings
(:data:`CLAIMS`) as one family (``optimizers_sequence.{json,csv,md,png}``, ``timings.json``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.data.atomic import prepare_output_dir, write_bytes_atomic, write_json_atomic
from docvo.study.intervals import Interval
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE, SEQUENCE_OPTIMIZERS, row_label
from docvo.study.report import write_sequence_rows_csv
from docvo.study.seeds import is_confirmatory
from docvo.study.sequence_report import cell_values, compare_rows, per_scene_lines, sequence_markdown, summarise_sequences
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import markdown_table, verdict_rows
from docvo.study.verdicts import RULE, Claim, ClaimTest, claim_tests, judge_family
from docvo.viz.study_plots import plot_sequence_accuracy

#: Margins, absolute, declared before any confirmatory run: RTE 0.05 points of % and ATE 3 mm,
#: the smallest changes of a 40-frame run that count (the ablation's margins).
RTE_MARGIN = 0.05
ATE_MARGIN = 0.003

_DEMO, _3X = SEQUENCE_NOISE
_OTHERS = [(o, lv) for o in SEQUENCE_OPTIMIZERS for lv in (1, 3) if (o, lv) != ("Gauss-Newton", 3)]


def _doc(noise: str, optimizer: str, levels: int) -> str:
    return row_label(noise, "doc", optimizer, levels)


def _street(name: str, statement: str, treatment: str, baseline: str) -> tuple[Claim, Claim]:
    """A street claim: decided on RTE, ATE secondary."""
    c = Claim(name, statement, "rte_percent", treatment, baseline, "lower", margin=RTE_MARGIN)
    return c, c.on("ate_rmse_m", ATE_MARGIN)


def _room(name: str, statement: str, treatment: str, baseline: str) -> Claim:
    """A room claim: decided on ATE alone (RTE over 0.1-1.7 m walks is too large and noisy)."""
    return Claim(name, statement, "ate_rmse_m", treatment, baseline, "lower", margin=ATE_MARGIN)


#: The README's findings of the 0-7 campaign as claims (DOC), declared before the confirmatory run
#: and judged as one family: scene -> its claims.  A row the image does not fit (3 levels on a toy
#: size) leaves its claim untested, and the report says so.
CLAIMS: dict[str, tuple[Claim, ...]] = {
    "street": (
        *_street("GN beats Adam at the demo noise", "on the street at the demo noise GN beats Adam (one level each)",
                 _doc(_DEMO, "Gauss-Newton", 1), _doc(_DEMO, "Adam", 1)),
        # "halves RTE" was read off the 0-7 means; the claim is the improvement, the size is descriptive
        *(c for o in SEQUENCE_OPTIMIZERS for c in _street(
            "3 levels beat Adam at 3x noise", f"at 3x noise on the street {o} with 3 levels beats Adam on one level",
            _doc(_3X, o, 3), _doc(_3X, "Adam", 1))),
    ),
    "room": (
        *(_room("GN with 3 levels is best in the room", f"in the room at the {noise} GN with 3 levels beats {o}, {lv} level{'s' if lv > 1 else ''}",
                _doc(noise, "Gauss-Newton", 3), _doc(noise, o, lv)) for noise in SEQUENCE_NOISE for o, lv in _OTHERS),
        *(_room("one-level second order is worse than Adam at 3x noise in the room",
                f"in the room at 3x noise Adam beats {o} on one level", _doc(_3X, "Adam", 1), _doc(_3X, o, 1))
          for o in ("Gauss-Newton", "Levenberg-Marquardt")),
    ),
}


def overview_markdown(per_scene: dict[str, Any]) -> str:
    """One table: a row per method, optimiser and pyramid depth, a column per (scene, noise), each
    entry the mean RTE and ATE over the scene's cells with their 95 % t intervals."""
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
    head = ["RTE % / ATE m, mean (95 % t)"] + [f"{scene}, {noise} ({n[scene]} seeds)" for scene, noise in columns]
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
    confirmatory = is_confirmatory(sc.seed for sc, _ in done)
    tests, untested = claim_family(per_scene)
    verdicts = judge_family(tests, confirmatory)
    prepare_output_dir(out)
    write_sequence_rows_csv(out / "optimizers_sequence.csv", [{**r, "scene": sc.scene, "seed": sc.seed} for sc, c in done for r in c["rows"].values()])
    doc = {
        "preset": "optimizers-sequence", "settings": settings_record(s), "cells": [sc.key for sc, _ in done],
        "scenes": {sc.key: c["scene"] for sc, c in done}, "segment_lengths": {sc.key: c["segment_lengths"] for sc, c in done},
        "pose_noise": SEQUENCE_NOISE, "optimizers": SEQUENCE_OPTIMIZERS, "depth": "ground truth (with its explainability mask)",
        "alignment": "se3", "per_scene": per_scene, "claims": {scene: [vars(c) for c in cs] for scene, cs in CLAIMS.items()},
        "untested_claims": untested, "confirmatory": confirmatory, "verdicts": verdicts, "verdict_rule": RULE,
    }
    write_json_atomic(out / "optimizers_sequence.json", doc)
    write_json_atomic(out / "timings.json", {"cells": {sc.key: c["seconds"] for sc, c in done}})
    status = "confirmatory (every seed 1000 and up)" if confirmatory else "exploratory (seeds below the confirmatory range 1000 and up)"
    text = (overview_markdown(per_scene) + f"\nVerdicts, {status}, one family of {len(verdicts)} tests (street: RTE primary, margin "
            f"{RTE_MARGIN} points, ATE secondary, {ATE_MARGIN} m; room: ATE primary, {ATE_MARGIN} m):\n\n"
            + (markdown_table(*verdict_rows(verdicts)) if verdicts else "none\n")
            + "".join(f"\nNot tested: {u['statement']} [{u['metric']}] ({u['reason']})." for u in untested) + f"\n\nRule: {RULE}\n\n"
            + "The paired differences of every row against Adam on one level (same method and noise) are descriptive, in "
            "optimizers_sequence.json.\n\n"
            + "\n".join(sequence_markdown(v["rows"], v["cells"], f"optimizers-sequence, {name}") for name, v in per_scene.items()))
    write_bytes_atomic(out / "optimizers_sequence.md", text.encode())
    plot_sequence_accuracy(per_scene, out / "optimizers_sequence.png")
    return doc


def claim_family(per_scene: dict[str, Any]) -> tuple[list[ClaimTest], list[dict[str, str]]]:
    """The tests of :data:`CLAIMS` on every scene of the campaign that has claims, as one family,
    and the claims left untested (a row absent: its scene not run, or 3 levels not fitting)."""
    tests, untested = [], []
    for scene, claims in CLAIMS.items():
        if scene not in per_scene:
            untested += [{"statement": c.statement, "metric": c.metric, "reason": f"scene {scene} not in the campaign"} for c in claims]
            continue
        rows = per_scene[scene]["rows"]
        for c in claims:
            missing = [r for r in (c.treatment, c.baseline) if r not in rows]
            if missing:
                untested.append({"statement": c.statement, "metric": c.metric, "reason": f"no row {', '.join(missing)}"})
                continue
            tests += claim_tests([c], cell_values(rows, c.metric), where=scene)
    return tests, untested


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: per scene, each row's mean RTE and ATE over the cells, then its verdicts."""
    return per_scene_lines({n: {**v, "verdicts": [d for d in doc["verdicts"] if d["where"] == n]} for n, v in doc["per_scene"].items()})
