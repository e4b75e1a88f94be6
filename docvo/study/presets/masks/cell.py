"""The ``masks`` cell: every mask configuration on one cell's pairs, with exact explainability."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence
from docvo.study.trials import run_configurations, tag_cell, with_methods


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


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every mask configuration on the cell's pairs (exact explainability)."""
    scene = scene_for(scene)
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i, explain="gt") for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=scene.stream_seed)
    records = run_configurations(pairs, table, with_methods(configurations(), s.methods), False)
    return {"records": tag_cell(records, scene.scene, scene.seed), "scene_params": scene.scene_params}
