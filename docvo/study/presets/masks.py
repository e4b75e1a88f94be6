"""``masks``: a street with moving cars under no mask, each occlusion form, explainability (ground
truth) and both; plus precision/recall of the masks against the renderer's exact occlusion and exact
unexplainable (dynamic or non-Lambertian) pixels."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import prepare_frame, warp_term
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, PresetSettings, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import write_study
from docvo.study.trials import run_configurations


def precision_recall(flagged: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """Precision and recall of the boolean mask ``flagged`` against ``truth`` (same shape), and their sizes."""
    tp = float((flagged & truth).sum())
    return {
        "precision": tp / max(float(flagged.sum()), 1.0),
        "recall": tp / max(float(truth.sum()), 1.0),
        "flagged": int(flagged.sum()),
        "truth": int(truth.sum()),
    }


def mask_quality(seq: Any, i: int) -> dict[str, Any]:
    """Precision/recall, at the true pose, of each occlusion form against the renderer's occlusion
    of frame ``i`` in frame ``i-1``, and of the truncation ``M_std`` against the exact unexplainable
    (dynamic or non-Lambertian) pixels, over the forward warp's valid pixels."""
    p = pair_from_sequence(seq, i, explain="gt")
    K = p.K[None]
    prev = prepare_frame(p.image_prev, p.depth_prev, K)
    cur = prepare_frame(p.image_cur, p.depth_cur, K)
    T = p.T_gt[None]
    occ_true = np.asarray(seq.occlusion(i), bool)
    unexplainable = ~np.asarray(seq.explainable_mask(i), bool) & (np.asarray(seq.depth(i)) > 0)
    out: dict[str, Any] = {"frame": i}
    # d_m = 5 m (paper) keeps every farther pixel, so most of a street is never masked; the
    # unbounded variant measures the depth test itself.
    for form in ("printed", "compensated"):
        for d_max, tag in ((DOCConfig().d_max, "paper_dm"), (float("inf"), "no_dm")):
            w = warp_term(prev, cur, T, K, EnergyTerms(loss="l1", occlusion=True, occlusion_form=form, d_max=d_max))
            valid = w.valid[0, 0].numpy()
            out[f"occlusion_{form}_{tag}"] = precision_recall(~w.occlusion[0, 0].numpy() & valid, occ_true & valid)
    w = warp_term(prev, cur, T, K, EnergyTerms(loss="l1_truncated", occlusion=False))
    valid = w.valid[0, 0].numpy()
    out["truncation_vs_unexplainable"] = precision_recall(valid & (w.weight[0, 0].numpy() == 0), unexplainable & valid)
    out["truncation_vs_occluded_or_unexplainable"] = precision_recall(valid & (w.weight[0, 0].numpy() == 0), (unexplainable | occ_true) & valid)
    return out


def run(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Write the mask study into ``out`` (4 moving cars unless ``s.scene.scene_params`` says otherwise)."""
    scene = s.scene if s.scene.scene_params else replace(s.scene, scene_params={"n_moving_cars": 4})
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i, explain="gt") for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=s.seed)
    base = DOCConfig()
    configs = {
        "no mask": ("doc", replace(base, occlusion_mask=False, explainability_mask=False)),
        "occlusion (printed)": ("doc", replace(base, occlusion_form="printed", explainability_mask=False)),
        "occlusion (compensated)": ("doc", replace(base, explainability_mask=False)),
        "occlusion (compensated, no d_m)": ("doc", replace(base, explainability_mask=False, d_max=float("inf"))),
        "explainability (gt)": ("doc", replace(base, occlusion_mask=False)),
        "both": ("doc", base),
        "both (no d_m)": ("doc", replace(base, d_max=float("inf"))),
    }
    records = run_configurations(pairs, table, configs, s.progress)
    quality = [mask_quality(seq, i) for i in scene.pair_frames]
    return write_study(out, records, s.criterion, {"preset": "masks", "settings": settings_record(s), "scene_params": scene.scene_params, "mask_quality": quality})
