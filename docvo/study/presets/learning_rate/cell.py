"""The ``lr`` cells: tuning cells, then held-out ones; each runs every rate of the grid."""

from __future__ import annotations

from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.seeds import check_split
from docvo.study.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence
from docvo.study.trials import run_configurations, tag_cell

LR_GRID = (1e-4, 3e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2)


def rates() -> dict[str, float]:
    """``label -> rate`` of the grid."""
    return {f"lr={lr:g}": lr for lr in LR_GRID}


def cells(s: PresetSettings, default_scenes: tuple[str, ...]) -> list[StudyScene]:
    """Tuning cells first, then the held-out (evaluation) cells; the two seed sets must not overlap."""
    check_split(s.tuning_seeds, s.seeds)
    return s.cells(default_scenes, s.tuning_seeds) + s.cells(default_scenes)


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every rate of the grid on the cell's pairs and table."""
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i) for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=scene.stream_seed)
    configs = {label: ("doc", DOCConfig(lr=lr)) for label, lr in rates().items()}
    return {"records": tag_cell(run_configurations(pairs, table, configs, False), scene.scene, scene.seed)}
