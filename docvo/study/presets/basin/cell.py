"""The ``basin`` cell: every configuration on one cell's rendered pairs and triplets, and where the
energy's own minimum lies."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.cases import PairCase, pair_from_sequence, triplet_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.settings import COMBINED, ROTATION_DEG, TRANSLATION_M, PresetSettings, StudyScene, render_study_sequence
from docvo.study.trials import energy_minimum, run_configurations, tag_cell, with_methods


def energy_minima(problems: list[PairCase], config: DOCConfig) -> list[dict[str, float]]:
    """:func:`docvo.study.trials.energy_minimum` of each problem, named."""
    out = []
    for p in problems:
        r, t = energy_minimum(p, config)
        out.append({"problem": p.name, "rot_deg": r, "trans_m": t})
    return out


def configurations() -> dict[str, tuple[str, DOCConfig]]:
    """The rows: ``label -> (method, config)``, the paper's DOC first (the reference)."""
    base = DOCConfig()
    return {
        f"DOC lr={base.lr:g}": ("doc", base),
        f"DOC lr={base.lr:g}, lr_t={4 * base.lr:g}": ("doc", replace(base, lr_translation=4 * base.lr)),
        f"DOC lr={base.lr:g}, 60 it": ("doc", replace(base, iterations=60)),
        f"DOC+ lr={base.lr:g}": ("doc+", base),
    }


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: its rendered pairs and triplets under every configuration, on the cell's own table."""
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i) for i in scene.pair_frames]
    triplets = [triplet_from_sequence(seq, i) for i in scene.pair_frames]
    table = make_table(ROTATION_DEG, TRANSLATION_M, COMBINED, trials=s.trials, seed=scene.stream_seed)
    records = run_configurations(pairs, table, with_methods(configurations(), s.methods), False, triplets)
    minima = [{"cell": scene.key, **m} for m in energy_minima(pairs, DOCConfig())]
    return {"records": tag_cell(records, scene.scene, scene.seed), "energy_minimum": minima}
