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
from docvo.study.presets.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import write_study
from docvo.study.trials import run_configurations, tag_cell
from docvo.study.verdicts import Claim

DEFAULT_SCENES = ("street",)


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


def scene_for(scene: StudyScene) -> StudyScene:
    """The cell's scene: a street gets 4 moving cars unless its parameters say otherwise."""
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
    """One cell: every mask configuration on the cell's pairs (exact explainability), and the
    masks' precision/recall at each pair."""
    scene = scene_for(scene)
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i, explain="gt") for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=scene.seed)
    records = run_configurations(pairs, table, configurations(), False)
    quality = [{"cell": scene.key, **mask_quality(seq, i)} for i in scene.pair_frames]
    return {"records": tag_cell(records, scene.scene, scene.seed), "mask_quality": quality, "scene_params": scene.scene_params}


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the mask study into ``out``, with the verdict on "masks help"."""
    records = [r for _, c in done for r in c["records"]]
    extra = {"preset": "masks", "settings": settings_record(s), "scene_params": {sc.key: c["scene_params"] for sc, c in done},
             "mask_quality": [q for _, c in done for q in c["mask_quality"]]}
    return write_study(out, records, s.criterion, extra, CLAIMS, title="masks: success over the table, exact explainability")
