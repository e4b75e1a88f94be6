"""CLI: help for every command, one-line errors, eval on two files, run on the analytic corridor."""

import json
import subprocess
import sys

import numpy as np
import pytest

from docvo.cli.main import main
from docvo.metrics.report import format_evaluation
from docvo.metrics.trajectory import evaluate
from docvo.data.trajectory_files import write_kitti, write_tum

COMMANDS = ["render", "run", "eval", "demo"]


@pytest.mark.parametrize("command", [[]] + [[c] for c in COMMANDS])
def test_help_exits_zero(command, capsys):
    with pytest.raises(SystemExit) as e:
        main(command + ["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert "usage: docvo" in text
    if command in (["run"], ["demo"]):
        assert "--lr-translation" in text and "(default: " in text


def test_import_is_light():
    code = "import sys, docvo.cli.main; print(any(m in sys.modules for m in ('torch', 'sim', 'matplotlib')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def one_line_error(capsys, argv, code=1):
    assert main(argv) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo")
    assert "Traceback" not in err[0]
    return err[0]


def test_errors_are_one_line(capsys, tmp_path):
    assert "no such sequence directory" in one_line_error(capsys, ["run", str(tmp_path / "missing")])
    assert "no such trajectory file" in one_line_error(capsys, ["eval", str(tmp_path / "a.txt"), str(tmp_path / "b.txt")])
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 3\n")
    assert "bad.txt:1" in one_line_error(capsys, ["eval", str(bad), str(bad)])
    assert "unknown depth source" in one_line_error(capsys, ["run", "analytic", "--frames", "3", "--working-size", "32x16",
                                                              "--depth", "lidar", "--out", str(tmp_path / "o")])


def test_unknown_method_is_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["run", "analytic", "--method", "dso"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice: 'dso'" in err[0]


def test_unknown_scene_is_one_line(capsys, tmp_path):
    assert "unknown scene 'moon'" in one_line_error(capsys, ["render", "--scene", "moon", "--frames", "2", "--out", str(tmp_path)])


def test_eval_prints_metrics(capsys, tmp_path):
    n = 60
    gt = np.tile(np.eye(4), (n, 1, 1))
    gt[:, 2, 3] = np.arange(n)
    est = gt.copy()
    est[:, 2, 3] *= 1.02
    write_kitti(tmp_path / "gt.txt", gt)
    write_kitti(tmp_path / "est.txt", est)
    assert main(["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt"), "--lengths", "10", "20"]) == 0
    out = capsys.readouterr().out
    assert "segment lengths 10, 20" in out
    rte = float(next(line for line in out.splitlines() if line.strip().startswith("RTE")).split()[1])
    # Devkit segments end at the first frame beyond the length: 11 m for 10 m (starts 0..40), 21 m
    # for 20 m (starts 0..30); a 2 % scale error gives 2.2 % and 2.1 % on them.
    assert rte == pytest.approx((5 * 2.2 + 4 * 2.1) / 9, abs=1e-6)
    assert "APE w.r.t. translation part" in out and "RPE w.r.t. rotation angle" in out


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


@pytest.mark.gl
def test_render_then_run(tmp_path, capsys):
    data = tmp_path / "street"
    assert main(["render", "--scene", "street", "--frames", "4", "--size", "64x32", "--out", str(data)]) == 0
    out = tmp_path / "out"
    assert main(["run", str(data), "--method", "none", "doc", "--out", str(out), "--no-progress", "--lengths", "1"]) == 0
    assert (out / "trajectory_doc.kitti.txt").is_file()


def test_demo_falls_back_to_the_analytic_corridor(capsys, tmp_path, monkeypatch):
    import docvo.cli.main

    def broken_render(*args, **kwargs):
        raise NotImplementedError("street is not written yet")

    monkeypatch.setattr(docvo.cli.main, "_render", broken_render)
    argv = ["demo", "--frames", "5", "--size", "64x24", "--data", str(tmp_path / "data"), "--out", str(tmp_path / "out"),
            "--no-progress", "--error-map-frames", "0", "--lengths", "1", "2"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "analytic ray-cast corridor" in captured.err
    assert "DOC+" in captured.out
    assert (tmp_path / "out" / "metrics.json").is_file()


def test_run_passes_optimizer_and_pyramid_to_the_correction(tmp_path):
    """--optimizer and --pyramid-levels reach DOCConfig: metrics.json records them."""
    import json

    from docvo.cli.main import main

    argv = ["run", "analytic", "--frames", "4", "--working-size", "64x32", "--method", "doc", "--iterations", "2",
            "--optimizer", "gauss-newton", "--pyramid-levels", "2", "--no-progress", "--out", str(tmp_path)]
    assert main(argv) == 0
    config = json.loads((tmp_path / "metrics.json").read_text())["parameters"]["config"]
    assert config["optimizer"] == "gauss-newton" and config["pyramid_levels"] == 2


def _walk(n: int) -> np.ndarray:
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = 0.1 * np.arange(n)
    T[:, 0, 3] = 0.02 * np.arange(n) ** 1.5
    return T


def test_eval_pairs_tum_files_by_timestamp(capsys, tmp_path):
    """A half-rate, 3 ms late TUM estimate is evaluated against the ground-truth poses nearest in
    time, the same report as evaluating those pairs directly."""
    gt = _walk(100)
    est = gt[::2].copy()
    est[:, 2, 3] *= 1.03
    t = 1305031102.0 + 0.01 * np.arange(100)
    write_tum(tmp_path / "gt.tum.txt", t, gt)
    write_tum(tmp_path / "est.tum.txt", t[::2] + 0.003, est)
    assert main(["eval", str(tmp_path / "gt.tum.txt"), str(tmp_path / "est.tum.txt"), "--lengths", "1", "2"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "associated 50 of at most 50 poses by timestamp (max diff 0.01 s, estimate offset 0 s)"
    want = format_evaluation(evaluate(gt[::2], est, (1.0, 2.0), "se3"), reference=str(tmp_path / "gt.tum.txt"),
                             estimate=str(tmp_path / "est.tum.txt"))
    assert out.split("\n", 1)[1].strip() == want.strip()


def test_eval_tum_offset_and_no_overlap(capsys, tmp_path):
    gt = _walk(30)
    t = 0.1 * np.arange(30)
    write_tum(tmp_path / "gt.txt", t, gt)
    write_tum(tmp_path / "est.txt", t + 100.0, gt)
    assert "no timestamps within 0.01 s" in one_line_error(capsys, ["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt")])
    assert main(["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt"), "--t-offset", "-100", "--lengths", "1"]) == 0
    assert capsys.readouterr().out.startswith("associated 30 of at most 30 poses")


def test_eval_without_timestamps_needs_equal_counts(capsys, tmp_path):
    write_kitti(tmp_path / "gt.txt", _walk(30))
    write_tum(tmp_path / "est.txt", 0.1 * np.arange(20), _walk(20))
    err = one_line_error(capsys, ["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt")])
    assert "has 30 poses but" in err and "has 20" in err and "paired line by line" in err
