"""``optimizers-sequence``: DOC and DOC+ over whole rendered ``street`` and ``room`` sequences (RTE,
RRE, ATE) per optimiser (Adam, Gauss-Newton, Levenberg-Marquardt), each on one level and on a
coarse-to-fine pyramid, from seeded noisy initial poses at the demo's noise and at three times its
random part; writes ``optimizers_sequence.{json,csv,png}``."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.data.atomic import prepare_output_dir, write_json_atomic
from docvo.metrics.trajectory import default_segment_lengths, evaluate, path_distances
from docvo.study.presets.settings import PresetSettings, render_study_sequence, settings_record
from docvo.study.report import write_sequence_rows_csv
from docvo.viz.study_plots import plot_sequence_accuracy
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise

#: Optimisers (DOCConfig changes), pyramid depths, scenes and pose-noise models.  The demo's noise
#: (``PoseNoise()``: 5 % scale bias, 0.15 deg and 2 cm per axis and frame) is inside every
#: optimiser's basin; three times its random part probes the basin's edge.
SEQUENCE_OPTIMIZERS: dict[str, dict[str, Any]] = {
    "Adam": {},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
}
SEQUENCE_PYRAMID_LEVELS = (1, 3)
SEQUENCE_SCENES = ("street", "room")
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


def _row_label(scene: str, noise: str, method: str, optimizer: str | None, levels: int | None) -> str:
    if method == "none":
        return f"{scene}, {noise}: initial poses"
    return f"{scene}, {noise}: {method.upper()} {optimizer}, {levels} level{'s' if levels != 1 else ''}"


def run(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Whole-sequence accuracy of each optimiser with and without a pyramid (the renderer's exact
    depth and explainability mask, every run of a scene and noise model from the same initial poses).

    The pyramid has ``SEQUENCE_PYRAMID_LEVELS[-1]`` levels, or fewer where the image is too small
    (the row records the levels used), with ``DOCConfig().iterations`` per level."""
    W, H = s.scene.size
    levels = sorted({min(n, max_pyramid_levels(H, W)) for n in SEQUENCE_PYRAMID_LEVELS})
    rows: dict[str, dict[str, Any]] = {}
    scenes_used: dict[str, Any] = {}
    jobs = [
        (sc, nz, m, o, lv)
        for sc in SEQUENCE_SCENES for nz in SEQUENCE_NOISE for m in ("doc", "doc+") for o in SEQUENCE_OPTIMIZERS for lv in levels
    ]
    bar = tqdm(total=len(jobs), desc="optimizers-sequence", unit="run", disable=not s.progress)
    for scene_name in SEQUENCE_SCENES:
        scene = replace(s.scene, scene=scene_name, frames=s.sequence_frames, scene_params={} if scene_name != s.scene.scene else s.scene.scene_params)
        seq = render_study_sequence(scene)
        scenes_used[scene_name] = {**asdict(scene), "size": list(scene.size)}
        gt = np.asarray(seq.poses, dtype=np.float64)
        lengths = sequence_segment_lengths(gt)
        depth = GroundTruthDepth(seq)
        for noise_name, noise in SEQUENCE_NOISE.items():
            init = NoisyGroundTruthPoses(gt, PoseNoise(**noise), seed=s.seed)
            base = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()
            rows[_row_label(scene_name, noise_name, "none", None, None)] = {
                **base, "scene": scene_name, "noise": noise_name, "method": "none", "optimizer": None, "levels": None, "fell_back": 0, "seconds": 0.0,
            }
            for method in ("doc", "doc+"):
                for opt_name, changes in SEQUENCE_OPTIMIZERS.items():
                    for lv in levels:
                        cfg = replace(DOCConfig(), **changes, pyramid_levels=lv)
                        t0 = time.perf_counter()
                        result = run_sequence(seq, method, depth, init, cfg, progress=False)
                        seconds = time.perf_counter() - t0
                        rows[_row_label(scene_name, noise_name, method, opt_name, lv)] = {
                            **evaluate(gt, result.poses, lengths, "se3").to_dict(), "scene": scene_name, "noise": noise_name,
                            "method": method, "optimizer": cfg.optimizer, "levels": lv, "fell_back": int(result.fell_back.sum()),
                            "seconds": seconds, "segment_lengths_m": list(lengths),
                        }
                        bar.update()
    bar.close()
    prepare_output_dir(out)
    write_sequence_rows_csv(out / "optimizers_sequence.csv", rows)
    doc = {
        "preset": "optimizers-sequence", "settings": settings_record(s), "scenes": scenes_used, "pose_noise": SEQUENCE_NOISE,
        "pyramid_levels": levels, "optimizers": SEQUENCE_OPTIMIZERS, "depth": "ground truth (with its explainability mask)",
        "alignment": "se3", "rows": rows,
    }
    write_json_atomic(out / "optimizers_sequence.json", doc)
    plot_sequence_accuracy(rows, out / "optimizers_sequence.png")
    return doc
