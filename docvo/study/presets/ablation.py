"""``ablation``: the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE)."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from docvo.correction.config import DOCConfig
from docvo.data.atomic import prepare_output_dir, write_json_atomic
from docvo.metrics.trajectory import default_segment_lengths, evaluate
from docvo.study.presets.settings import PresetSettings, render_study_sequence, settings_record
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses

#: Table III's rows: label -> (method, DOCConfig changes).
ABLATION_ROWS: dict[str, tuple[str, dict[str, Any]]] = {
    "(a) DOC w/o mask": ("doc", dict(occlusion_mask=False, explainability_mask=False)),
    "(b) w/ explainability mask": ("doc", dict(occlusion_mask=False)),
    "(c) w/ occlusion mask": ("doc", dict(explainability_mask=False)),
    "(d) DOC w/o truncation": ("doc", dict(loss="l1")),
    "(e) DOC w/ SSIM": ("doc", dict(loss="ssim")),
    "(f) DOC": ("doc", dict()),
    "(g) DOC+ w/ SSIM": ("doc+", dict(loss="ssim")),
    "(h) DOC+": ("doc+", dict()),
}


def run(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Table III on a rendered street with moving cars: each row a whole-sequence run from the same
    noisy initial poses, ground-truth depth and ground-truth explainability; writes ``ablation.json``."""
    scene = replace(s.scene, frames=s.sequence_frames, scene_params=s.scene.scene_params or {"n_moving_cars": 4})
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = default_segment_lengths(gt)
    init = NoisyGroundTruthPoses(gt, seed=s.seed)
    depth = GroundTruthDepth(seq)
    rows = {}
    baseline = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3")
    rows["initial poses"] = baseline.to_dict()
    for label, (method, fields) in tqdm(ABLATION_ROWS.items(), desc="ablation", disable=not s.progress):
        result = run_sequence(seq, method, depth, init, replace(DOCConfig(), **fields), progress=False)
        rows[label] = evaluate(gt, result.poses, lengths, "se3").to_dict()
    doc = {"preset": "ablation", "settings": settings_record(s), "scene": asdict(scene), "segment_lengths": list(lengths), "rows": rows}
    prepare_output_dir(out)
    write_json_atomic(out / "ablation.json", doc)
    return doc
