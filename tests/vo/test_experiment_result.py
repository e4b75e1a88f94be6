"""experiment_result: the table an experiment prints (the paper's Table II, plus speed)."""

import pytest

from docvo.vo.experiment import run_experiment
from docvo.vo.experiment_result import format_table
from docvo.vo.settings import ExperimentSettings


@pytest.fixture(scope="module")
def experiment(corridor, tmp_path_factory):
    settings = ExperimentSettings(methods=("none", "doc"), frames=6, error_map_frames=0, progress=False,
                                  segment_lengths=(2.0, 4.0))
    return run_experiment(corridor, settings, tmp_path_factory.mktemp("run"), log=lambda s: None)


def test_table_has_a_row_per_method_and_names_the_lengths(experiment):
    """A header naming the frames, initial poses and segment lengths, then RTE, RRE, ATE and FPS per
    method, labelled as the paper's rows; the result's table is format_table of its parts."""
    table = experiment.table()
    head, columns, *rows = table.splitlines()
    assert head.startswith("6 frames, initial poses: gt-noisy;") and "segment lengths 2, 4 m" in head
    assert columns.split() == ["Method", "RTE", "(%)", "RRE", "(deg/100m)", "ATE", "(m)", "FPS"]
    assert [r.split()[0] for r in rows] == ["initial", "DOC"]
    assert f"{experiment.evaluations['doc'].ate.rmse:>9.2f}{experiment.runs['doc'].fps:>8.1f}" in rows[1]
    assert table == format_table(experiment.evaluations, experiment.runs, experiment.segment_lengths, "gt-noisy")


def test_table_without_ground_truth_has_speed_only(experiment):
    """No evaluations: the frames, the reason and one FPS per method."""
    table = format_table({}, experiment.runs, (), "gt-noisy")
    lines = table.splitlines()
    assert "no ground-truth poses" in lines[0] and lines[1].split() == ["Method", "FPS"]
    assert len(lines) == 2 + len(experiment.runs)
