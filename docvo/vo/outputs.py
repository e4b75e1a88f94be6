"""What a run leaves in its output directory (file names are fixed so scripts can find them):

* ``trajectory_<method>.kitti.txt`` and ``trajectory_<method>.tum.txt`` (``<method>`` = ``none``,
  ``doc``, ``doc_plus``, a plug-in's ``mod_Name``: :func:`method_slug`): the estimate ``T_e_c``, rewritten atomically during the run (checkpoints)
  and once at the end; ``ground_truth.kitti.txt`` / ``.tum.txt`` in the same first-camera frame.
* ``metrics.json``: per method RTE, RRE, ATE, RPE (:meth:`EvaluationResult.to_dict`) with speed and
  fallback counts, the segment lengths, every parameter and the seed (atomic).
* ``top_view.png``, ``frame_errors.png``, ``error_maps_<method>_<frame>.png`` (Fig. 3),
  ``map_<method>.ply`` and ``map_<method>.png`` (Fig. 1).

The trajectories are written while the methods run (:class:`TrajectoryCheckpoint`,
:func:`write_ground_truth`); everything else once they are done, by :func:`write_run`.

TUM timestamps are the sequence's own (``seq.times``: TUM RGB-D stamps, KITTI ``times.txt``) when it
has them, else ``i / fps`` with ``fps`` from the sequence metadata, else 10 Hz.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from docvo.data.atomic import write_json_atomic
from docvo.data.ply import write_ply
from docvo.geometry.trajectory import rebase_to_first
from docvo.data.trajectory_files import write_kitti, write_tum
from docvo.metrics.trajectory import EvaluationResult
from docvo.viz.run_plots import plot_error_maps, plot_frame_errors, plot_point_cloud_map, plot_top_view
from docvo.vo.experiment_result import NO_GROUND_TRUTH, ExperimentResult
from docvo.vo.pipeline import RunResult

DEFAULT_FPS = 10.0


def _plain_slug(method: str) -> str:
    if ":" in method:
        module, name = method.rsplit(":", 1)
        stem = module.replace("\\", "/").rsplit("/", 1)[-1]
        stem = stem[:-3] if stem.endswith(".py") else stem.rsplit(".", 1)[-1]
        method = f"{stem}_{name}"
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", method.replace("+", "_plus"))


def method_slug(method: str, methods: Sequence[str] = ()) -> str:
    """File-name form of ``method`` among the run's ``methods``: ``doc+`` -> ``doc_plus``; an import path
    ``dir/mod.py:Name`` or ``pkg.mod:Name`` -> ``mod_Name`` (characters outside ``[A-Za-z0-9_.-]``
    become ``_``), with ``_`` and 8 hex digits of the spec's SHA-256 appended when another of ``methods``
    has the same form (``a/m.py:M`` and ``b/m.py:M``), so that no two methods share a file.  A
    built-in's name never changes."""
    slug = _plain_slug(method)
    if ":" in method and any(m != method and _plain_slug(m) == slug for m in methods):
        slug += "_" + hashlib.sha256(method.encode("utf-8")).hexdigest()[:8]
    return slug


def trajectory_paths(out_dir: str | Path, name: str, methods: Sequence[str] = ()) -> tuple[Path, Path]:
    """``(kitti, tum)`` paths of trajectory ``name`` (a method of the run's ``methods``, or ``ground_truth``)."""
    out = Path(out_dir)
    stem = name if name == "ground_truth" else f"trajectory_{method_slug(name, methods)}"
    return out / f"{stem}.kitti.txt", out / f"{stem}.tum.txt"


def timestamps(n: int, meta: Mapping[str, Any], times: ArrayLike | None = None) -> NDArray[np.float64]:
    """The first ``n`` of the sequence's ``times`` when given (and finite), else ``i / fps`` for ``i < n``
    (``meta["fps"]`` if present, positive and finite, else 10 Hz)."""
    if times is not None:
        t = np.asarray(times, dtype=np.float64)
        if t.ndim == 1 and t.size >= n and np.isfinite(t[:n]).all():
            return t[:n].copy()
    fps = meta.get("fps")
    # a missing, non-numeric, non-positive or non-finite rate (a hand-edited meta.json) means 10 Hz
    fps = float(fps) if isinstance(fps, (int, float)) and not isinstance(fps, bool) and 0 < fps < float("inf") else DEFAULT_FPS
    return np.arange(n, dtype=np.float64) / fps


class TrajectoryCheckpoint:
    """A pipeline checkpoint: writes the poses done so far as KITTI and TUM (atomic rewrites)."""

    def __init__(self, out_dir: str | Path, name: str, meta: Mapping[str, Any], times: ArrayLike | None = None,
                 methods: Sequence[str] = ()) -> None:
        self.kitti, self.tum = trajectory_paths(out_dir, name, methods)
        self.meta = meta
        self.times = times

    def __call__(self, poses: NDArray[np.float64]) -> None:
        write_kitti(self.kitti, poses)
        write_tum(self.tum, timestamps(len(poses), self.meta, self.times), poses)


def write_ground_truth(out_dir: str | Path, gt_w_c: NDArray[np.float64], meta: Mapping[str, Any],
                       times: ArrayLike | None = None) -> None:
    """Ground truth in the first camera's frame (the estimates' world frame; first pose identity)."""
    TrajectoryCheckpoint(out_dir, "ground_truth", meta, times)(rebase_to_first(gt_w_c))


def run_summary(run: RunResult) -> dict[str, Any]:
    """Speed and correction statistics of one run, for ``metrics.json``."""
    corrected = run.method != "none"
    return {
        "frames": len(run.poses),
        "seconds": run.seconds,
        "fps": run.fps,
        "working_size": list(run.size),
        "fell_back_frames": int(run.fell_back.sum()) if corrected else None,
        "mean_loss_initial": float(np.mean(run.loss_initial)) if corrected else None,
        "mean_loss_final": float(np.mean(run.loss_final)) if corrected else None,
    }


def write_metrics(
    path: str | Path,
    evaluations: Mapping[str, EvaluationResult],
    runs: Mapping[str, RunResult],
    segment_lengths: tuple[float, ...],
    parameters: Mapping[str, Any],
    sequence_meta: Mapping[str, Any],
    not_evaluated: str | None = None,
) -> None:
    """``metrics.json``: results per method, segment lengths, parameters (with the seed), sequence
    metadata; ``evaluated`` says whether there are metrics, and ``not_evaluated`` why not (a
    sequence without ground truth: then every run has its speed and correction statistics only)."""
    write_json_atomic(path, {
        "segment_lengths_m": list(segment_lengths),
        "parameters": dict(parameters),
        "seed": parameters.get("seed"),
        "sequence": dict(sequence_meta),
        "evaluated": not_evaluated is None,
        **({"not_evaluated": not_evaluated} if not_evaluated is not None else {}),
        "results": {m: {**(evaluations[m].to_dict() if m in evaluations else {}), **run_summary(runs[m])} for m in runs},
    })


def write_run(out_dir: str | Path, result: ExperimentResult) -> None:
    """Everything but the trajectories, from ``result``: ``metrics.json``, the top view, the per-frame
    errors (with ground truth), each method's error maps and its PLY map with its figure."""
    out = Path(out_dir)
    gt = result.ground_truth
    write_metrics(out / "metrics.json", result.evaluations, result.runs, result.segment_lengths, result.parameters,
                  result.sequence_meta, None if gt is not None else NO_GROUND_TRUTH)
    estimates = {result.labels[m]: r.poses for m, r in result.runs.items()}
    plot_top_view(out / "top_view.png", gt, estimates)
    if gt is not None:
        plot_frame_errors(out / "frame_errors.png", gt, estimates, result.settings.alignment)
    slug = {m: method_slug(m, tuple(result.runs)) for m in result.runs}
    for m, r in result.runs.items():
        for maps in r.samples:
            plot_error_maps(out / f"error_maps_{slug[m]}_{maps.frame:04d}.png", maps, result.labels[m])
    for m, cloud in result.maps.items():
        write_ply(out / f"map_{slug[m]}.ply", cloud.points, cloud.colors, "docvo point-cloud map (estimate's world frame)")
        plot_point_cloud_map(out / f"map_{slug[m]}.png", cloud, gt, result.runs[m].poses, result.labels[m],
                             seed=result.settings.seed)
