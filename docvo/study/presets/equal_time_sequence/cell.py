"""The ``equal-time-sequence`` cell: every noise model and row over one cell's whole rendered
sequence, each run's wall time per frame recorded with its metrics."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.correction.warm_up import warm_up
from docvo.metrics.trajectory import evaluate
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE, sequence_segment_lengths
from docvo.study.settings import PresetSettings, StudyScene, render_study_sequence
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise

#: The rows (DOC): label -> DOCConfig changes.  The Adam rows come first, fewest iterations first.
ROWS: dict[str, dict[str, Any]] = {
    "Adam (paper)": {},
    "Adam, 60 iterations": {"iterations": 60},
    "Adam, 100 iterations": {"iterations": 100},
    "Gauss-Newton, 3 levels": {"optimizer": "gauss-newton", "pyramid_levels": 3},
    "Levenberg-Marquardt, 3 levels": {"optimizer": "levenberg-marquardt", "pyramid_levels": 3},
}


def row_label(noise: str, row: str) -> str:
    """A row of one scene's table, e.g. ``demo noise: Gauss-Newton, 3 levels``."""
    return f"{noise}: {row}"


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One (scene, seed) cell: every noise model and row on one rendered ``s.sequence_frames``-frame
    sequence with the renderer's exact depth and explainability, every row of a noise model from the
    same initial poses; each run's wall time per frame is recorded with its metrics."""
    scene = replace(scene, frames=s.sequence_frames)
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = sequence_segment_lengths(gt)
    depth = GroundTruthDepth(seq)
    fit = max_pyramid_levels(scene.size[1], scene.size[0])
    configs = {name: replace(DOCConfig(), **changes) for name, changes in ROWS.items()}
    configs = {name: replace(cfg, pyramid_levels=min(cfg.pyramid_levels, fit)) for name, cfg in configs.items()}
    # Each row's kernels loaded before the timed runs: in a 4-frame run the first row's load had
    # doubled its time per frame.
    warm_up(configs.values())
    rows: dict[str, dict[str, Any]] = {}
    for noise_name, noise in SEQUENCE_NOISE.items():
        init = NoisyGroundTruthPoses(gt, PoseNoise(**noise), seed=scene.stream_seed)
        base = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()
        rows[row_label(noise_name, "initial poses")] = {**base, "noise": noise_name, "row": "initial poses", "seconds_per_frame": 0.0,
                                                        "levels": None, "fell_back": 0}
        for name, cfg in configs.items():
            t0 = time.perf_counter()
            result = run_sequence(seq, "doc", depth, init, cfg, progress=False)
            seconds = time.perf_counter() - t0
            rows[row_label(noise_name, name)] = {**evaluate(gt, result.poses, lengths, "se3").to_dict(), "noise": noise_name, "row": name,
                                                 "seconds_per_frame": seconds / len(seq.poses), "levels": cfg.pyramid_levels,
                                                 "fell_back": int(result.fell_back.sum())}
    return {"rows": rows, "segment_lengths": list(lengths), "scene": {**asdict(scene), "size": list(scene.size)}}
