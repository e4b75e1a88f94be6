"""The ``ablation`` cell: every Table III row and every ``d_m`` of row (f) over one cell's whole
rendered sequence, from the same seeded noisy initial poses."""

from __future__ import annotations

from dataclasses import asdict, replace
from typing import Any

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.metrics.trajectory import default_segment_lengths, evaluate
from docvo.study.settings import PresetSettings, StudyScene, render_study_sequence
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
#: The d_m sweep: row (f) with other occlusion distances (the paper's is 5 m).
DM_ROWS: dict[str, tuple[str, dict[str, Any]]] = {
    "(f) d_m = 2 m": ("doc", dict(d_max=2.0)),
    "(f) d_m = 10 m": ("doc", dict(d_max=10.0)),
    "(f) no d_m": ("doc", dict(d_max=float("inf"))),
}
ROWS = {**ABLATION_ROWS, **DM_ROWS}


def scene_for(scene: StudyScene, frames: int) -> StudyScene:
    """The cell's sequence: ``frames`` long; the plain street gets 4 moving cars unless told
    otherwise (a variant keeps its own parameters)."""
    params = scene.scene_params or ({"n_moving_cars": 4} if scene.scene == "street" else {})
    return replace(scene, frames=frames, scene_params=params)


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every row from the same seeded noisy initial poses, with the renderer's exact depth
    and explainability."""
    scene = scene_for(scene, s.sequence_frames)
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = default_segment_lengths(gt)
    init = NoisyGroundTruthPoses(gt, seed=scene.stream_seed)
    depth = GroundTruthDepth(seq)
    rows = {"initial poses": evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()}
    for label, (method, fields) in ROWS.items():
        result = run_sequence(seq, method, depth, init, replace(DOCConfig(), **fields), progress=False)
        rows[label] = evaluate(gt, result.poses, lengths, "se3").to_dict()
    return {"rows": rows, "segment_lengths": list(lengths), "scene": {**asdict(scene), "size": list(scene.size)}}
