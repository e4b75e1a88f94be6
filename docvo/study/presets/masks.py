"""``masks``: the success rate over a perturbation table (rotation, translation, combined) under no mask, each occlusion
form (and ``d_m``), explainability (ground truth) and both, on the street with moving cars and on
the mask variants of :mod:`sim.variants` (near occluders, traffic).  How well each mask finds what
it removes is the ``mask-quality`` preset's."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import write_study
from docvo.study.trials import with_methods, run_configurations, tag_cell
from docvo.study.verdicts import Claim

#: ``--method`` rows run beside the preset's own (:func:`docvo.study.trials.with_methods`).
TAKES_METHODS = True
DEFAULT_SCENES = ("street", "street-occluders", "street-traffic")


def scene_for(scene: StudyScene) -> StudyScene:
    """The cell's scene: the plain street gets 4 moving cars unless its parameters say otherwise (a
    variant keeps its own)."""
    if scene.scene == "street" and not scene.scene_params:
        return replace(scene, scene_params={"n_moving_cars": 4})
    return scene


def configurations() -> dict[str, tuple[str, DOCConfig]]:
    """The rows: ``label -> (method, config)``, no mask first (the reference)."""
    base = DOCConfig()
    return {
        "no mask": ("doc", replace(base, occlusion_mask=False, explainability_mask=False)),
        "occlusion (printed)": ("doc", replace(base, occlusion_form="printed", explainability_mask=False)),
        "occlusion (compensated)": ("doc", replace(base, explainability_mask=False)),
        "occlusion (compensated, d_m = 2 m)": ("doc", replace(base, explainability_mask=False, d_max=2.0)),
        "occlusion (compensated, d_m = 10 m)": ("doc", replace(base, explainability_mask=False, d_max=10.0)),
        "occlusion (compensated, no d_m)": ("doc", replace(base, explainability_mask=False, d_max=float("inf"))),
        "explainability (gt)": ("doc", replace(base, occlusion_mask=False)),
        "both": ("doc", base),
        "both (no d_m)": ("doc", replace(base, d_max=float("inf"))),
    }


#: The paper's claim this preset tests, on the success rate per cell (margin: 2 points).
CLAIMS = (
    Claim(name="masks help", statement="masks help (Table III: (a) -> (f))", metric="success_rate",
          treatment="both", baseline="no mask", better="higher", margin=0.02),
)


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every mask configuration on the cell's pairs (exact explainability)."""
    scene = scene_for(scene)
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i, explain="gt") for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=scene.seed)
    records = run_configurations(pairs, table, with_methods(configurations(), s.methods), False)
    return {"records": tag_cell(records, scene.scene, scene.seed), "scene_params": scene.scene_params}


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the mask study into ``out``, with the verdict on "masks help"."""
    records = [r for _, c in done for r in c["records"]]
    extra = {"preset": "masks", "settings": settings_record(s), "scene_params": {sc.key: c["scene_params"] for sc, c in done}}
    return write_study(out, records, s.criterion, extra, CLAIMS, title="masks: success over the table, exact explainability")
