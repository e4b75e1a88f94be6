"""The ``optimizers`` cell: every optimiser row on one cell's pairs and the full basin table."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.study.cases import pair_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.settings import COMBINED, ROTATION_DEG, TRANSLATION_M, PresetSettings, StudyScene, render_study_sequence
from docvo.study.trials import run_configurations, tag_cell, with_methods

#: The configurations: label -> DOCConfig changes.
OPTIMIZER_ROWS: dict[str, dict[str, Any]] = {
    "Adam (paper)": {},
    "Adam, 40 iterations": {"iterations": 40},
    "Adam, 60 iterations": {"iterations": 60},
    "Adam, 80 iterations": {"iterations": 80},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
    "Levenberg-Marquardt, Huber": {"optimizer": "levenberg-marquardt", "robust": "huber"},
    "Adam, 3 levels": {"pyramid_levels": 3},
    "Gauss-Newton, 3 levels": {"optimizer": "gauss-newton", "pyramid_levels": 3},
    "Levenberg-Marquardt, 3 levels": {"optimizer": "levenberg-marquardt", "pyramid_levels": 3},
}


def configurations(size: tuple[int, int]) -> dict[str, tuple[str, DOCConfig]]:
    """The rows at image ``size`` (W, H).  Pyramid rows keep their label; on images too small for 3
    levels they use the most that fit (the summary's config records the levels used)."""
    fit = max_pyramid_levels(size[1], size[0])
    configs = {}
    for label, changes in OPTIMIZER_ROWS.items():
        ch = {**changes, "pyramid_levels": min(changes.get("pyramid_levels", 1), fit)}
        configs[label] = ("doc", replace(DOCConfig(), **ch))
    return configs


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every optimiser row on the cell's pairs and the full basin table."""
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i) for i in scene.pair_frames]
    table = make_table(ROTATION_DEG, TRANSLATION_M, COMBINED, trials=s.trials, seed=scene.stream_seed)
    records = run_configurations(pairs, table, with_methods(configurations(scene.size), s.methods), False)
    return {"records": tag_cell(records, scene.scene, scene.seed)}
