"""run_experiment as a new user meets it: sources checked before the first method runs, a sequence
without ground-truth poses run all the same (trajectories written, metrics skipped), and a result
that holds what the outputs are drawn from."""

import json
import re

import numpy as np

import pytest

from docvo.data.trajectory_files import write_kitti
from docvo.vo.depth_sources import DepthSourceError
from docvo.vo.experiment import run_experiment
from docvo.vo.experiment_result import NO_GROUND_TRUTH
from docvo.vo.settings import ExperimentSettings
from docvo.networks.config import SHIPPED_CHECKPOINT


class Without:
    """``seq`` with its ground-truth poses and/or depth taken away (as a KITTI folder has no depth,
    and a test sequence no poses)."""

    def __init__(self, seq, poses=True, depth=True):
        self._seq, self._depth = seq, depth
        self.poses = seq.poses if poses else None

    def __getattr__(self, name):
        return getattr(self._seq, name)

    def __len__(self):
        return len(self._seq)

    def depth(self, i):
        return self._seq.depth(i) if self._depth else None


def test_missing_depth_fails_before_any_method_runs(corridor, tmp_path):
    """A sequence without depth fails before the 'none' row runs or the output folder is made, and
    the message names the options that give it depth."""
    out = tmp_path / "run"
    logged = []
    settings = ExperimentSettings(methods=("none", "doc"), frames=4, progress=False)
    with pytest.raises(DepthSourceError, match="frame 0 has none.*--depth network --init network --checkpoint " + re.escape(SHIPPED_CHECKPOINT)):
        run_experiment(Without(corridor, depth=False), settings, out, log=logged.append)
    assert logged == [] and not out.exists()


def test_a_sequence_without_ground_truth_is_run_and_not_evaluated(corridor, tmp_path):
    """Initial poses from a file, no ground truth: every method runs, its trajectory is written,
    metrics.json says why there are no metrics, and the table has speed only."""
    init = tmp_path / "init.kitti.txt"
    write_kitti(init, corridor.poses[:5])
    out = tmp_path / "run"
    settings = ExperimentSettings(methods=("none", "doc"), frames=5, init=f"file:{init}", progress=False)
    logged = []
    result = run_experiment(Without(corridor, poses=False), settings, out, log=logged.append)
    assert any(NO_GROUND_TRUTH in line for line in logged)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["evaluated"] is False and metrics["not_evaluated"] == NO_GROUND_TRUTH
    assert set(metrics["results"]) == {"none", "doc"} and "rte_percent" not in metrics["results"]["doc"]
    assert metrics["results"]["doc"]["frames"] == 5
    assert (out / "trajectory_doc.kitti.txt").is_file() and not (out / "ground_truth.kitti.txt").exists()
    assert (out / "top_view.png").is_file() and not (out / "frame_errors.png").exists()
    assert NO_GROUND_TRUTH in result.table() and np.isfinite(result.runs["doc"].poses).all()


def test_the_result_holds_each_method_run_evaluated_and_mapped(corridor, tmp_path):
    """Per method, in order: its run, its evaluation against the frames' ground truth, its label and
    its map (the same per-frame points, moved by that method's poses); the parameters name the
    resolved sources and lengths."""
    settings = ExperimentSettings(methods=("none", "doc"), frames=5, error_map_frames=1, map_stride=8, progress=False)
    result = run_experiment(corridor, settings, tmp_path / "run", log=lambda s: None)
    assert list(result.runs) == list(result.evaluations) == list(result.maps) == ["none", "doc"]
    assert result.labels == {"none": "initial poses (none)", "doc": "DOC"} and result.settings is settings
    np.testing.assert_array_equal(result.ground_truth, corridor.poses[:5])
    assert result.evaluations["doc"].num_poses == 5 and result.out_dir == tmp_path / "run"
    assert result.parameters["frames"] == 5 and result.parameters["segment_lengths"] == list(result.segment_lengths)
    assert result.parameters["init_source"]["source"] == "gt-noisy"
    assert [m.frame for m in result.runs["doc"].samples] == [2] and result.runs["none"].samples == []
    none, doc = result.maps["none"], result.maps["doc"]
    assert len(none) == len(doc) > 0
    np.testing.assert_array_equal(none.colors, doc.colors)
    assert not np.array_equal(none.points, doc.points)
    assert result.sequence_meta == corridor.meta
