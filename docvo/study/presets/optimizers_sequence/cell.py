"""The ``optimizers-sequence`` cell: every noise model, method, optimiser and pyramid depth over one
cell's whole rendered sequence."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.metrics.trajectory import default_segment_lengths, evaluate, path_distances
from docvo.study.settings import PresetSettings, StudyScene, render_study_sequence
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise

#: Optimisers (DOCConfig changes), pyramid depths and pose-noise models.  The demo's noise
#: (``PoseNoise()``: 5 % scale bias, 0.15 deg and 2 cm per axis and frame) is inside every
#: optimiser's basin; three times its random part probes the basin's edge.
SEQUENCE_OPTIMIZERS: dict[str, dict[str, Any]] = {
    "Adam": {},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
}
SEQUENCE_PYRAMID_LEVELS = (1, 3)
SEQUENCE_NOISE: dict[str, dict[str, float]] = {
    "demo noise": {"scale_bias": 0.05, "rotation_deg": 0.15, "translation_m": 0.02},
    "3x noise": {"scale_bias": 0.05, "rotation_deg": 0.45, "translation_m": 0.06},
}

_SHORT_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5)


def sequence_segment_lengths(gt_w_c: np.ndarray) -> tuple[float, ...]:
    """:func:`docvo.metrics.trajectory.default_segment_lengths`, extended to paths under 13 m (a 40-frame room
    walk is about 1.4 m): ``step * (1..8)`` with ``step`` the largest of 0.01, 0.02, 0.05, 0.1, 0.2,
    0.25, 0.5 m such that ``8 step <= 0.6 * path length`` (0.01 m if none)."""
    length = float(path_distances(np.asarray(gt_w_c, dtype=np.float64))[-1])
    if 8 * 1.0 <= 0.6 * length:
        return default_segment_lengths(gt_w_c)
    fitting = [st for st in _SHORT_STEPS if 8 * st <= 0.6 * length]
    step = fitting[-1] if fitting else _SHORT_STEPS[0]
    return tuple(round(step * k, 6) for k in range(1, 9))


def row_label(noise: str, method: str, optimizer: str | None, levels: int | None) -> str:
    """A row of one scene's table, e.g. ``demo noise: DOC Gauss-Newton, 3 levels``."""
    if method == "none":
        return f"{noise}: initial poses"
    return f"{noise}: {method.upper()} {optimizer}, {levels} level{'s' if levels != 1 else ''}"


def pyramid_levels(size: tuple[int, int]) -> list[int]:
    """:data:`SEQUENCE_PYRAMID_LEVELS`, each capped at the most that fit an image of ``size`` (W, H)."""
    W, H = size
    return sorted({min(n, max_pyramid_levels(H, W)) for n in SEQUENCE_PYRAMID_LEVELS})


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One (scene, seed) cell: every noise model, method, optimiser and pyramid depth on one rendered
    ``s.sequence_frames``-frame sequence with the renderer's exact depth and explainability, every
    run of a noise model from the same initial poses (seeded by the cell)."""
    scene = replace(scene, frames=s.sequence_frames)
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = sequence_segment_lengths(gt)
    depth = GroundTruthDepth(seq)
    rows: dict[str, dict[str, Any]] = {}
    seconds: dict[str, float] = {}
    for noise_name, noise in SEQUENCE_NOISE.items():
        init = NoisyGroundTruthPoses(gt, PoseNoise(**noise), seed=scene.stream_seed)
        base = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()
        rows[row_label(noise_name, "none", None, None)] = {**base, "noise": noise_name, "method": "none", "optimizer": None, "levels": None, "fell_back": 0}
        for method in ("doc", "doc+"):
            for opt_name, changes in SEQUENCE_OPTIMIZERS.items():
                for lv in pyramid_levels(scene.size):
                    cfg = replace(DOCConfig(), **changes, pyramid_levels=lv)
                    t0 = time.perf_counter()
                    result = run_sequence(seq, method, depth, init, cfg, progress=False)
                    label = row_label(noise_name, method, opt_name, lv)
                    seconds[label] = time.perf_counter() - t0
                    rows[label] = {**evaluate(gt, result.poses, lengths, "se3").to_dict(), "noise": noise_name, "method": method,
                                   "optimizer": cfg.optimizer, "levels": lv, "fell_back": int(result.fell_back.sum())}
    return {"rows": rows, "seconds": seconds, "segment_lengths": list(lengths), "scene": {**asdict(scene), "size": list(scene.size)}}
