"""One experiment: several methods over one sequence, evaluated, with every output written.

This is what ``docvo run`` and ``docvo demo`` do (the CLI only parses arguments and loads data), as
a list of steps: check the settings against the sequence, build the depth and initial-pose sources
from their specs (and check the depth), run each method (:func:`docvo.vo.pipeline.run_sequence`)
with its trajectory checkpointed into the output directory and evaluate it against ground truth
(:func:`docvo.metrics.trajectory.evaluate`), assemble each method's point-cloud map, and write the
rest (:func:`docvo.vo.outputs.write_run`). The :class:`~docvo.vo.experiment_result.ExperimentResult`
formats the table shaped like the paper's Table II. The run owns its output folder
(:mod:`docvo.data.run_directory`): a rerun replaces the earlier run whole, once it is complete.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import check_pyramid_size
from docvo.data.resize import at_resolution, resize_nearest
from docvo.data.run_directory import owned_output
from docvo.data.sequence import Sequence
from docvo.geometry.point_cloud import PointCloud, assemble_map, frame_points
from docvo.memory import BYTES_PER_PIXEL_CORRECTION, check_memory
from docvo.metrics.trajectory import EvaluationResult, default_segment_lengths, evaluate
from docvo.networks.config import SHIPPED_CHECKPOINT
from docvo.vo.default_rows import METHOD_LABELS
from docvo.vo.depth_sources import DepthSource, DepthSourceError, NetworkDepth, depth_source_from_spec, image_batch
from docvo.vo.experiment_result import NO_GROUND_TRUTH, ExperimentResult
from docvo.vo.method_registry import make_method
from docvo.vo.outputs import TrajectoryCheckpoint, write_ground_truth, write_run
from docvo.vo.pipeline import RunResult, run_sequence
from docvo.vo.pose_sources import NetworkPoses, PoseSource, pose_source_from_spec
from docvo.vo.settings import ExperimentSettings

#: The file of a run's output written before run manifests, named when such a folder is refused.
RUN_SIGNATURE = ("metrics.json",)


def _sample_frames(n: int, count: int) -> list[int]:
    """``count`` evenly spaced frames in ``1 .. n-1``."""
    if count <= 0:
        return []
    return sorted({int(round(x)) for x in np.linspace(1, n - 1, count + 2)[1:-1]})


def _check_settings(seq: Sequence, settings: ExperimentSettings) -> int:
    """The number of frames to run, after checking the ground truth's length, the frames, the working
    size's memory and the pyramid against ``seq`` (refused now rather than after the first method)."""
    if seq.poses is not None and len(seq.poses) != len(seq):
        raise ValueError(f"the sequence has {len(seq.poses)} ground-truth poses for {len(seq)} frames")
    n = len(seq) if settings.frames is None else settings.frames
    if not 2 <= n <= len(seq):
        raise ValueError(f"frames must be between 2 and {len(seq)} (the sequence length), got {n}")
    W, H = settings.working_size or seq.size
    check_memory(f"working_size={W}x{H}", W * H * BYTES_PER_PIXEL_CORRECTION)
    if settings.config.pyramid_levels > 1:
        check_pyramid_size(settings.config.pyramid_levels, H, W)
    return n


def _sources(seq: Sequence, n: int, settings: ExperimentSettings) -> tuple[DepthSource, PoseSource]:
    """Depth and initial-pose sources from their specs; ``network`` loads ``settings.checkpoint``."""
    nets = None
    if "network" in (settings.depth, settings.init):
        if settings.checkpoint is None:
            raise ValueError("checkpoint is required for depth='network' or init='network' (a networks.pt written by docvo train)")
        from docvo.networks.checkpoint import load_networks

        nets = load_networks(settings.checkpoint)
        name = Path(settings.checkpoint).name
    if settings.depth == "network":
        depth: DepthSource = NetworkDepth(nets[0].predict, name=f"Depth-CNN {name}")
    else:
        depth = depth_source_from_spec(settings.depth, seq, settings.depth_sigma, settings.depth_scale_bias, settings.seed)
    if settings.init == "network":
        init: PoseSource = NetworkPoses(nets[1].predict, name=f"Pose-CNN {name}")
    else:
        init = pose_source_from_spec(settings.init, seq.poses, n, settings.pose_noise, settings.seed, getattr(seq, "times", None))
    return depth, init


def _check_depth_source(seq: Sequence, depth: DepthSource) -> None:
    """The depth of frame 0, so that a sequence without depth fails before the first method runs,
    with the options that give it depth."""
    image = image_batch(seq.image(0))
    try:
        depth.depth(0, image)
    except DepthSourceError as e:
        raise DepthSourceError(
            f"{e}, or the Depth-CNN's: depth='network', init='network', checkpoint={SHIPPED_CHECKPOINT!r} "
            f"(docvo run: --depth network --init network --checkpoint {SHIPPED_CHECKPOINT})") from e


def method_labels(methods: tuple[str, ...], config: DOCConfig) -> dict[str, str]:
    """Row label of each method: the built-ins' (``METHOD_LABELS``), else the method's ``name``."""
    return {m: METHOD_LABELS[m] if m in METHOD_LABELS else make_method(m, config).name for m in methods}


def run_experiment(
    seq: Sequence, settings: ExperimentSettings, out_dir: str | Path, log: Callable[[str], None] = print
) -> ExperimentResult:
    """Run every method of ``settings`` on ``seq`` and write all outputs into ``out_dir``.

    Every source is checked before the first method runs (a missing depth fails now, not after the
    ``none`` row).  A sequence without ground-truth poses is run all the same: trajectories, maps
    and ``metrics.json`` (speed and correction statistics, ``evaluated: false`` with the reason)
    are written, and the metrics are skipped."""
    n = _check_settings(seq, settings)
    gt = None if seq.poses is None else np.asarray(seq.poses[:n], dtype=np.float64)
    lengths = settings.segment_lengths or (default_segment_lengths(gt) if gt is not None else ())
    depth, init = _sources(seq, n, settings)
    if any(m != "none" for m in settings.methods):
        _check_depth_source(seq, depth)
    with owned_output(out_dir, "run", RUN_SIGNATURE) as out:
        times = getattr(seq, "times", None)  # real stamps for the TUM files, where the sequence has them
        if gt is not None:
            write_ground_truth(out, gt, seq.meta, times)
        else:
            log(f"no ground-truth poses: {NO_GROUND_TRUTH}")
        labels = method_labels(settings.methods, settings.config)
        runs: dict[str, RunResult] = {}
        evaluations: dict[str, EvaluationResult] = {}
        for method in settings.methods:
            runs[method] = _run_method(seq, method, depth, init, n, settings, TrajectoryCheckpoint(out, method, seq.meta, times, settings.methods))
            if gt is not None:
                evaluations[method] = evaluate(gt, runs[method].poses, lengths, settings.alignment)
            log(_run_line(labels[method], runs[method], evaluations.get(method)))
        result = ExperimentResult(
            runs, evaluations, tuple(lengths), Path(out_dir), settings, labels, gt,
            parameters=_parameters(settings, lengths, depth, init, n), sequence_meta=seq.meta,
            maps=_maps(seq, depth, n, settings, runs),
        )
        write_run(out, result)
    return result


def _run_method(seq: Sequence, method: str, depth: DepthSource, init: PoseSource, n: int, settings: ExperimentSettings,
                checkpoint: TrajectoryCheckpoint) -> RunResult:
    """One method over the first ``n`` frames, with the settings' correction, working size, sample
    frames for the error maps, checkpoints and progress bar."""
    return run_sequence(
        seq, method, depth, init, settings.config, n_frames=n, working_size=settings.working_size,
        sample_frames=_sample_frames(n, settings.error_map_frames), checkpoint=checkpoint,
        checkpoint_every=settings.checkpoint_every, progress=settings.progress,
    )


def _run_line(label: str, run: RunResult, evaluation: EvaluationResult | None) -> str:
    """The line logged after a method's run: its metrics (or that it was not evaluated) and speed."""
    found = evaluation if evaluation is not None else f"{len(run.poses)} frames, not evaluated"
    return f"{label}: {found}  [{run.fps:.1f} frames/s]"


def _parameters(settings: ExperimentSettings, lengths: tuple[float, ...], depth: DepthSource, init: PoseSource,
                n: int) -> dict[str, Any]:
    """metrics.json's parameters: the settings, and what the segment lengths and sources resolved to."""
    return {**settings.to_dict(), "segment_lengths": list(lengths), "depth_source": depth.describe(),
            "init_source": init.describe(), "frames": n}


def _maps(seq: Sequence, depth: DepthSource, n: int, settings: ExperimentSettings,
          runs: Mapping[str, RunResult]) -> dict[str, PointCloud]:
    """Each method's point-cloud map: the same camera-frame points of every frame, moved by its poses."""
    per_frame = _camera_points(seq, depth, n, settings)
    return {m: assemble_map(per_frame, r.poses) for m, r in runs.items()}


def _camera_points(seq: Sequence, depth: DepthSource, n: int, settings: ExperimentSettings) -> list[PointCloud]:
    """Each frame's subsampled points in its own camera frame, from the run's depth source."""
    work = at_resolution(seq, settings.working_size)
    points = []
    for i in range(n):
        image = work.image(i)
        image_t = image_batch(image)
        d = resize_nearest(depth.depth(i, image_t), tuple(work.size))
        points.append(frame_points(image, d, work.K, settings.map_stride, settings.map_max_depth))
    return points
