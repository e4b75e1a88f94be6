"""docvo run: the analytic corridor end to end, options reaching the library, one-line errors."""

import json

import pytest

from docvo.cli import main
from docvo.networks.config import SHIPPED_CHECKPOINT


def test_run_analytic_end_to_end(capsys, tmp_path):
    out = tmp_path / "run"
    argv = ["run", "analytic", "--frames", "5", "--working-size", "64x24", "--method", "none", "doc",
            "--out", str(out), "--no-progress", "--error-map-frames", "1", "--lengths", "1", "2"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "RTE (%)" in text and "DOC" in text
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics["results"]) == ["none", "doc"]
    assert metrics["parameters"]["working_size"] == [64, 24]


def test_run_passes_optimizer_and_pyramid_to_the_correction(tmp_path):
    """--optimizer and --pyramid-levels reach DOCConfig: metrics.json records them."""
    argv = ["run", "analytic", "--frames", "4", "--working-size", "64x32", "--method", "doc", "--iterations", "2",
            "--optimizer", "gauss-newton", "--pyramid-levels", "2", "--no-progress", "--out", str(tmp_path)]
    assert main(argv) == 0
    config = json.loads((tmp_path / "metrics.json").read_text())["parameters"]["config"]
    assert config["optimizer"] == "gauss-newton" and config["pyramid_levels"] == 2


def one_line_error(capsys, argv):
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo run: error: ")
    return err[0]


def test_errors_are_one_line(capsys, tmp_path):
    assert "no such sequence directory" in one_line_error(capsys, ["run", str(tmp_path / "missing")])
    assert "unknown depth source" in one_line_error(capsys, ["run", "analytic", "--frames", "3", "--working-size", "32x16",
                                                              "--depth", "lidar", "--out", str(tmp_path / "o")])


@pytest.mark.parametrize("argv,message", [
    (["--map-stride", "0"], "map_stride must be >= 1, got 0 (--map-stride)"),
    (["--error-map-frames", "-1"], "error_map_frames must be >= 0, got -1 (--error-map-frames)"),
    (["--lr", "0"], "DOCConfig.lr must be a positive finite number, got 0.0 (--lr)"),
    (["--init", "network"], "(--checkpoint)"),
])
def test_library_messages_get_the_option_they_name(argv, message, capsys, tmp_path):
    """The library names its own argument; the command line adds the option that sets it."""
    err = one_line_error(capsys, ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--no-progress",
                                  "--out", str(tmp_path), *argv])
    assert err.endswith(message), err


def _kitti_folder(tmp_path, depth: bool, poses: bool):
    """A KITTI odometry sequence folder as downloaded (no meta.json), with or without depth and poses."""
    import shutil

    from docvo.synthetic.corridor import warmed_corridor
    from docvo.testing.dataset_layouts import write_kitti_odometry

    seq = warmed_corridor(5, (64, 24))
    root = write_kitti_odometry(seq, tmp_path / "sequences" / "00")
    for name in ("meta.json", *(() if poses else ("poses.txt",))):
        (root / name).unlink()
    for name in ("dynamic", "explainable", "occlusion", "flow", *(() if depth else ("depth",))):
        shutil.rmtree(root / name)
    return root, seq


def test_a_folder_without_depth_fails_before_the_first_method_and_says_what_to_pass(capsys, tmp_path):
    root, _ = _kitti_folder(tmp_path, depth=False, poses=True)
    out = tmp_path / "out"
    err = one_line_error(capsys, ["run", str(root), "--method", "none", "doc", "--no-progress", "--out", str(out)])
    assert "frame 0 has none" in err and f"--depth network --init network --checkpoint {SHIPPED_CHECKPOINT}" in err
    assert "RTE" not in capsys.readouterr().out and not out.exists()   # no 'none' row was run first


def test_a_folder_without_poses_runs_and_writes_unevaluated_trajectories(capsys, tmp_path):
    from docvo.data.trajectory_files import write_kitti

    root, seq = _kitti_folder(tmp_path, depth=True, poses=False)
    write_kitti(tmp_path / "init.txt", seq.poses)
    out = tmp_path / "out"
    assert main(["run", str(root), "--method", "none", "doc", "--init", f"file:{tmp_path / 'init.txt'}",
                 "--depth", f"dir:{root / 'depth'}", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "not evaluated" in text and "RTE (%)" not in text
    assert json.loads((out / "metrics.json").read_text())["evaluated"] is False
    assert (out / "trajectory_doc.kitti.txt").is_file()
