"""``sweeps``: the loss (truncated L1, L1, SSIM), the depth source (exact; log-normal noise of sigma
0.05 and 0.1; a +5 % scale bias), photometric nuisances (exposure change, sensor noise, moving cars)
and the scene (``street``, ``room``) on one shared perturbation table."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import write_study
from docvo.study.trials import run_trials, tag_cell
from docvo.study.verdicts import Claim
from docvo.vo.depth_sources import NoisyGroundTruthDepth

DEFAULT_SCENES = ("street",)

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


#: The paper's claims this preset tests, on the success rate per cell.  "About as good" is an
#: equivalence within 5 points; an improvement smaller than 2 points is "no effect".
CLAIMS = (
    Claim(name="truncation helps", statement="truncation helps (Table III: (d) -> (f))", metric="success_rate",
          treatment="truncated L1 (default)", baseline="loss: L1", better="higher", margin=0.02),
    Claim(name="SSIM about as good", statement="SSIM is about as good as truncated L1 (Table III: (e) vs (f))", metric="success_rate",
          treatment="loss: SSIM + L1", baseline="truncated L1 (default)", better="higher", kind="equivalent", margin=0.05),
)


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every sweep row on the cell's table; each scene variant rendered once, with the
    cell's seed (which also seeds the depth noise)."""
    table = make_table((0.5, 1.0, 2.0), (0.02, 0.05, 0.1), COMBINED[:2], trials=s.trials, seed=scene.seed)
    sequences: dict[str, Any] = {}
    records = []
    for label, (scene_changes, noise, config_changes) in SWEEP_ROWS.items():
        variant = replace(scene, **scene_changes)
        key = repr(asdict(variant))
        if key not in sequences:
            sequences[key] = render_study_sequence(variant)
        seq = sequences[key]
        depth = None if noise is None else NoisyGroundTruthDepth(seq, sigma=noise[0], scale_bias=noise[1], seed=scene.seed)
        cfg = replace(DOCConfig(), **config_changes)
        for i in variant.pair_frames:
            records.append(run_trials(pair_from_sequence(seq, i, depth=depth), table, cfg, label=label))
    return {"records": tag_cell(records, scene.scene, scene.seed)}


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the sweep study into ``out``, with verdicts on truncation and SSIM."""
    records = [r for _, c in done for r in c["records"]]
    rows = {label: {"scene": replace(s.scene, **ch).scene, **ch, "depth_noise": n, "config": cc} for label, (ch, n, cc) in SWEEP_ROWS.items()}
    return write_study(out, records, s.criterion, {"preset": "sweeps", "settings": settings_record(s), "sweep_rows": rows}, CLAIMS,
                       title="sweeps: success over one shared table")
