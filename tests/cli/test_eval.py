"""docvo eval: metrics of two trajectory files, TUM files paired by timestamp, one-line errors."""

import numpy as np
import pytest

from docvo.cli import main
from docvo.data.trajectory_files import write_kitti, write_tum
from docvo.metrics.report import format_evaluation
from docvo.metrics.trajectory import evaluate


def one_line_error(capsys, argv, code=1):
    assert main(argv) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo eval: error: ")
    return err[0]


def walk(n: int) -> np.ndarray:
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = 0.1 * np.arange(n)
    T[:, 0, 3] = 0.02 * np.arange(n) ** 1.5
    return T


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


def test_eval_pairs_tum_files_by_timestamp(capsys, tmp_path):
    """A half-rate, 3 ms late TUM estimate is evaluated against the ground-truth poses nearest in
    time, the same report as evaluating those pairs directly."""
    gt = walk(100)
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
    gt = walk(30)
    t = 0.1 * np.arange(30)
    write_tum(tmp_path / "gt.txt", t, gt)
    write_tum(tmp_path / "est.txt", t + 100.0, gt)
    assert "no timestamps within 0.01 s" in one_line_error(capsys, ["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt")])
    assert main(["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt"), "--t-offset", "-100", "--lengths", "1"]) == 0
    assert capsys.readouterr().out.startswith("associated 30 of at most 30 poses")


def test_eval_without_timestamps_needs_equal_counts(capsys, tmp_path):
    write_kitti(tmp_path / "gt.txt", walk(30))
    write_tum(tmp_path / "est.txt", 0.1 * np.arange(20), walk(20))
    err = one_line_error(capsys, ["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt")])
    assert "has 30 poses but" in err and "has 20" in err and "paired line by line" in err


def test_eval_bad_files_are_one_line(capsys, tmp_path):
    assert "no such trajectory file" in one_line_error(capsys, ["eval", str(tmp_path / "a.txt"), str(tmp_path / "b.txt")])
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 3\n")
    assert "bad.txt:1" in one_line_error(capsys, ["eval", str(bad), str(bad)])


def test_eval_scores_a_kitti_length_path_on_the_devkit_lengths(capsys, tmp_path):
    """A 920 m path (KITTI 10's length) is scored on the devkit's 100..800 m by default and the
    header says so; a 60 m path gets scaled lengths, flagged as not comparable."""
    n = 921
    gt = np.tile(np.eye(4), (n, 1, 1))
    gt[:, 2, 3] = np.arange(n, dtype=float)
    est = gt.copy()
    est[:, 2, 3] *= 1.01
    write_kitti(tmp_path / "gt.txt", gt)
    write_kitti(tmp_path / "est.txt", est)
    assert main(["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt")]) == 0
    out = capsys.readouterr().out
    assert "segment lengths 100, 200, 300, 400, 500, 600, 700, 800 (m; the KITTI devkit's lengths)" in out
    write_kitti(tmp_path / "gt60.txt", gt[:61])
    write_kitti(tmp_path / "est60.txt", est[:61])
    assert main(["eval", str(tmp_path / "gt60.txt"), str(tmp_path / "est60.txt")]) == 0
    assert "not comparable with published KITTI figures" in capsys.readouterr().out


def test_eval_without_a_fitting_segment_still_prints_ate_and_rpe(capsys, tmp_path):
    write_kitti(tmp_path / "gt.txt", walk(30))
    write_kitti(tmp_path / "est.txt", walk(30))
    assert main(["eval", str(tmp_path / "gt.txt"), str(tmp_path / "est.txt"), "--lengths", "500"]) == 0
    out = capsys.readouterr().out
    assert "RTE and RRE not computed: no KITTI segment fits" in out and "ATE rmse" in out
