"""The ``sweeps`` cell: every sweep row on one cell's table, each scene variant rendered once."""

from __future__ import annotations

from dataclasses import asdict, replace
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.cases import pair_from_sequence
from docvo.study.perturbations import make_table
from docvo.study.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence
from docvo.study.trials import run_trials, tag_cell
from docvo.vo.depth_sources import NoisyGroundTruthDepth

#: The variations: label -> (scene changes, depth noise (sigma, scale bias) or None for exact depth,
#: DOCConfig changes).  Every row uses the same perturbation table.
SWEEP_ROWS: dict[str, tuple[dict[str, Any], tuple[float, float] | None, dict[str, Any]]] = {
    "truncated L1 (default)": ({}, None, {}),
    "loss: L1": ({}, None, {"loss": "l1"}),
    "loss: SSIM + L1": ({}, None, {"loss": "ssim"}),
    "depth: noise sigma 0.05": ({}, (0.05, 0.0), {}),
    "depth: noise sigma 0.10": ({}, (0.10, 0.0), {}),
    "depth: scale +5%": ({}, (0.0, 0.05), {}),
    "exposure change (log-gain std 0.1)": ({"options": {"exposure_std": 0.1}}, None, {}),
    "sensor noise (std 0.02)": ({"options": {"noise_std": 0.02}}, None, {}),
    "moving cars (4)": ({"scene_params": {"n_moving_cars": 4}}, None, {}),
    "scene: room": ({"scene": "room", "scene_params": {}}, None, {}),
}


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every sweep row on the cell's table; each scene variant rendered once, with the
    cell's seed (which also seeds the depth noise)."""
    table = make_table((0.5, 1.0, 2.0), (0.02, 0.05, 0.1), COMBINED[:2], trials=s.trials, seed=scene.stream_seed)
    sequences: dict[str, Any] = {}
    records = []
    for label, (scene_changes, noise, config_changes) in SWEEP_ROWS.items():
        variant = replace(scene, **scene_changes)
        key = repr(asdict(variant))
        if key not in sequences:
            sequences[key] = render_study_sequence(variant)
        seq = sequences[key]
        depth = None if noise is None else NoisyGroundTruthDepth(seq, sigma=noise[0], scale_bias=noise[1], seed=scene.stream_seed)
        cfg = replace(DOCConfig(), **config_changes)
        for i in variant.pair_frames:
            records.append(run_trials(pair_from_sequence(seq, i, depth=depth), table, cfg, label=label))
    return {"records": tag_cell(records, scene.scene, scene.seed)}
