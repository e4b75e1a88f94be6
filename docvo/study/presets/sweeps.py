"""``sweeps``: the loss (truncated L1, L1, SSIM), the depth source (exact; log-normal noise of sigma
0.05 and 0.1; a +5 % scale bias), photometric nuisances (exposure change, sensor noise, moving cars)
and the scene (``street``, ``room``) on one shared perturbation table."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from docvo.correction.config import DOCConfig
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, PresetSettings, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import write_study
from docvo.study.trials import run_trials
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


def run(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Write the sweep study into ``out``; each scene variant is rendered once."""
    table = make_table((0.5, 1.0, 2.0), (0.02, 0.05, 0.1), COMBINED[:2], trials=s.trials, seed=s.seed)
    sequences: dict[str, Any] = {}
    records = []
    for label, (scene_changes, noise, config_changes) in tqdm(SWEEP_ROWS.items(), desc="sweeps", disable=not s.progress):
        scene = replace(s.scene, **scene_changes)
        key = repr(asdict(scene))
        if key not in sequences:
            sequences[key] = render_study_sequence(scene)
        seq = sequences[key]
        depth = None if noise is None else NoisyGroundTruthDepth(seq, sigma=noise[0], scale_bias=noise[1], seed=s.seed)
        cfg = replace(DOCConfig(), **config_changes)
        for i in scene.pair_frames:
            records.append(run_trials(pair_from_sequence(seq, i, depth=depth), table, cfg, label=label))
    rows = {label: {"scene": replace(s.scene, **ch).scene, **ch, "depth_noise": n, "config": cc} for label, (ch, n, cc) in SWEEP_ROWS.items()}
    return write_study(out, records, s.criterion, {"preset": "sweeps", "settings": settings_record(s), "sweep_rows": rows})
