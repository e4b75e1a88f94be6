"""run_experiment as a new user meets it: sources checked before the first method runs, and a
sequence without ground-truth poses run all the same (trajectories written, metrics skipped)."""

import json

import numpy as np
import pytest

from docvo.data.trajectory_files import write_kitti
from docvo.vo.depth_sources import DepthSourceError
from docvo.vo.experiment import NO_GROUND_TRUTH, run_experiment
from docvo.vo.settings import ExperimentSettings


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
    with pytest.raises(DepthSourceError, match="frame 0 has none.*--depth network --init network --checkpoint checkpoints/tiny_street/networks.pt"):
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
