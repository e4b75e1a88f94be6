"""What one experiment found: each method's run and evaluation, the maps, and its Table II text.

:func:`docvo.vo.experiment.run_experiment` makes an :class:`ExperimentResult`,
:func:`docvo.vo.outputs.write_run` writes it, and :meth:`ExperimentResult.table` is what ``docvo run``
and ``docvo demo`` print: one row per method, RTE (%), RRE (deg/100 m), ATE (m) as the paper's
Table II, plus speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from docvo.geometry.point_cloud import PointCloud
from docvo.metrics.trajectory import EvaluationResult
from docvo.vo.default_rows import METHOD_LABELS
from docvo.vo.pipeline import RunResult
from docvo.vo.settings import ExperimentSettings

#: Why a run without ground-truth poses has no metrics (printed and stored in metrics.json).
NO_GROUND_TRUTH = "the sequence has no ground-truth poses, so the trajectories are written but not evaluated"


@dataclass
class ExperimentResult:
    """Runs and evaluations per method, and everything the outputs of the run are drawn from.

    Attributes:
        runs: per method (in the order run), its :class:`RunResult`.
        evaluations: per method, against ground truth; empty without ground truth.
        segment_lengths: the KITTI segment lengths used (m).
        out_dir: where the outputs went.
        settings: the experiment's settings.
        labels: per method, its row label (:func:`docvo.vo.experiment.method_labels`).
        ground_truth: ``(N, 4, 4)`` ``T_w_c`` of the frames run, or None.
        parameters: the settings with what the sources and lengths resolved to (metrics.json's).
        sequence_meta: the sequence's metadata.
        maps: per method, its point-cloud map in the estimate's world frame.
    """

    runs: dict[str, RunResult]
    evaluations: dict[str, EvaluationResult]
    segment_lengths: tuple[float, ...]
    out_dir: Path
    settings: ExperimentSettings
    labels: dict[str, str]
    ground_truth: NDArray[np.float64] | None
    parameters: dict[str, Any]
    sequence_meta: Mapping[str, Any]
    maps: dict[str, PointCloud]

    def table(self) -> str:
        return format_table(self.evaluations, self.runs, self.segment_lengths, self.settings.init)


def format_table(
    evaluations: Mapping[str, EvaluationResult], runs: Mapping[str, RunResult], segment_lengths: tuple[float, ...], init: str
) -> str:
    """Rows per method, columns RTE (%), RRE (deg/100m), ATE (m) as the paper's Table II, plus speed."""
    if not evaluations:   # no ground truth: speed only
        rows = [f"{'Method':<22}{'FPS':>8}"] + [f"{METHOD_LABELS.get(m, r.method):<22}{r.fps:>8.1f}" for m, r in runs.items()]
        return f"{next(iter(runs.values())).poses.shape[0]} frames, initial poses: {init}; {NO_GROUND_TRUTH}\n" + "\n".join(rows)
    any_eval = next(iter(evaluations.values()))
    lengths = ", ".join(f"{x:g}" for x in segment_lengths)
    which = "the devkit's" if any_eval.devkit_lengths else "scaled to the path, not the devkit's"
    head = (
        f"{any_eval.num_poses} frames, initial poses: {init}; RTE/RRE over segment lengths {lengths} m "
        f"({which}; {any_eval.num_segments} segments); ATE after {any_eval.alignment} alignment\n"
    )
    if not any_eval.has_kitti:
        head += f"RTE and RRE not computed: {any_eval.kitti_note}\n"
    rows = [f"{'Method':<22}{'RTE (%)':>9}{'RRE (deg/100m)':>16}{'ATE (m)':>9}{'FPS':>8}"]
    for m, e in evaluations.items():
        rte, rre = (f"{e.rte_percent:>9.2f}", f"{e.rre_deg_per_100m:>16.2f}") if e.has_kitti else (f"{'-':>9}", f"{'-':>16}")
        rows.append(f"{METHOD_LABELS.get(m, runs[m].method):<22}{rte}{rre}{e.ate.rmse:>9.2f}{runs[m].fps:>8.1f}")
    return head + "\n".join(rows)
