"""Outputs of an experiment: trajectories (written during the run), and metrics.json, figures and PLY
maps (write_run, from the result alone)."""

import json

import numpy as np
import pytest

from docvo.data.trajectory_files import read_kitti, read_tum
from docvo.vo.experiment import run_experiment
from docvo.vo.outputs import write_run
from docvo.vo.settings import ExperimentSettings

# Its module-scoped fixture is built once per test process: keep the module's tests on one (make test's --dist loadgroup).
pytestmark = pytest.mark.xdist_group("vo_outputs")


@pytest.fixture(scope="module")
def experiment(corridor, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    settings = ExperimentSettings(frames=8, error_map_frames=1, map_stride=4, progress=False, segment_lengths=(2.0, 4.0))
    return run_experiment(corridor, settings, out, log=lambda s: None)


def test_files_written(experiment):
    out = experiment.out_dir
    for name in ["top_view.png", "frame_errors.png", "metrics.json", "ground_truth.kitti.txt"]:
        assert (out / name).stat().st_size > 0, name
    for slug in ["none", "doc", "doc_plus"]:
        assert len(read_kitti(out / f"trajectory_{slug}.kitti.txt")) == 8
        stamps, poses = read_tum(out / f"trajectory_{slug}.tum.txt")
        assert len(poses) == 8 and np.isfinite(poses).all()
        assert (out / f"map_{slug}.png").stat().st_size > 0
    assert sorted(p.name for p in out.glob("error_maps_*.png")) == ["error_maps_doc_0004.png", "error_maps_doc_plus_0004.png"]
    np.testing.assert_allclose(read_kitti(out / "ground_truth.kitti.txt")[0], np.eye(4), atol=1e-12)


def test_metrics_json(experiment):
    m = json.loads((experiment.out_dir / "metrics.json").read_text())
    assert m["segment_lengths_m"] == [2.0, 4.0]
    assert m["seed"] == 0
    assert m["parameters"]["config"]["lr"] == pytest.approx(5e-3)
    assert m["parameters"]["init_source"]["source"] == "gt-noisy"
    for method in ["none", "doc", "doc+"]:
        r = m["results"][method]
        for key in ["rte_percent", "rre_deg_per_100m", "fps", "segment_lengths"]:
            assert key in r
        assert r["ate"]["rmse"] >= 0
    assert m["results"]["doc"]["ate"]["rmse"] < m["results"]["none"]["ate"]["rmse"]


def test_ply_file(experiment):
    data = (experiment.out_dir / "map_doc.ply").read_bytes()
    header, _, body = data.partition(b"end_header\n")
    n = int(header.split(b"element vertex ")[1].split(b"\n")[0])
    assert n > 0 and len(body) == n * 15
    assert header.startswith(b"ply\nformat binary_little_endian 1.0\n")


def test_write_run_draws_everything_but_the_trajectories_from_the_result(experiment, tmp_path):
    """write_run, given the result alone, writes the run's metrics.json, figures and maps again, byte
    for byte; the trajectories are the run's own (its checkpoints), not write_run's."""
    write_run(tmp_path, experiment)
    written = sorted(p.name for p in tmp_path.iterdir())
    expected = sorted(p.name for p in experiment.out_dir.iterdir()
                      if not p.name.startswith(".") and not p.name.endswith((".kitti.txt", ".tum.txt")))
    assert written == expected and "metrics.json" in written and "map_doc.ply" in written
    for name in written:
        assert (tmp_path / name).read_bytes() == (experiment.out_dir / name).read_bytes(), name
