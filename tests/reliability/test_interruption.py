"""Interruption: ``docvo run``, ``docvo study`` and ``docvo train`` killed with SIGKILL part-way.

Properties checked on the output directory a killed process leaves behind:

* every file in it is complete and readable (trajectories parse, JSON loads, PNGs decode,
  checkpoints load): outputs are written to a hidden temporary file and renamed, so at worst a
  hidden ``.NAME.*.tmp`` file is left over, which nothing reads and the next run in that directory
  deletes once it is a minute old (``docvo.data.atomic.prepare_output_dir``);
* the same command run again in the same directory completes, and what the killed run had
  written is consistent with the complete run (trajectory prefixes line for line; a resumed
  training reaches the final step).

SIGKILL is what a crash or an OOM kill does; it gives the process no chance to clean up, unlike
Ctrl-C (``KeyboardInterrupt``, exit 130, see :mod:`docvo.cli`).
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from docvo.cli import main
from docvo.data.trajectory_files import read_kitti, read_tum
from docvo.networks.checkpoint import load_checkpoint
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.training.config import sized, tiny
from docvo.training.trainer import train

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
REPO = Path(__file__).resolve().parents[2]


def start(argv: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, *argv], cwd=REPO, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def kill_when(proc: subprocess.Popen, path: Path, timeout: float = 120.0) -> bool:
    """SIGKILL ``proc`` as soon as ``path`` exists; False if the process ended first."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists():
            proc.send_signal(signal.SIGKILL)
            proc.wait(30)
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.005)
    proc.kill()
    pytest.fail(f"{path} did not appear within {timeout} s: {proc.stderr.read().decode()[-2000:]}")


def assert_all_readable(out: Path) -> list[str]:
    """Every visible file of ``out`` parses by its kind; returns the names of leftover temporaries."""
    leftovers = []
    for f in sorted(out.iterdir()):
        if f.name.startswith(".") and f.name.endswith(".tmp"):
            leftovers.append(f.name)
            continue
        if f.name.endswith(".kitti.txt"):
            assert np.isfinite(read_kitti(f)).all()
        elif f.name.endswith(".tum.txt"):
            assert np.isfinite(read_tum(f)[1]).all()
        elif f.suffix == ".json":
            json.loads(f.read_text())
        elif f.suffix == ".png":
            assert cv2.imread(str(f)) is not None, f
        elif f.suffix == ".csv":
            rows = [r for r in csv.reader(f.read_text().splitlines()) if r and not r[0].startswith("#")]
            assert rows and all(len(r) == len(rows[0]) for r in rows), f
        elif f.suffix == ".ply":
            head = f.read_bytes()
            n = int(next(line for line in head.split(b"\n") if line.startswith(b"element vertex")).split()[-1])
            assert n >= 0 and b"end_header" in head
        elif f.suffix == ".pt":
            load_checkpoint(f)
    return leftovers


RUN = ["run", "analytic", "--frames", "40", "--working-size", "48x16", "--method", "none", "doc", "--iterations", "5",
       "--no-progress", "--lengths", "5", "10", "--error-map-frames", "1", "--map-stride", "4"]


def test_killed_run_leaves_readable_outputs_and_reruns_cleanly(tmp_path, capsys) -> None:
    """docvo run SIGKILLed after its first DOC checkpoint (frame 10): every file readable; a rerun in
    the same directory completes, and the killed run's trajectory is a prefix of the complete one."""
    out = tmp_path / "run"
    proc = start(["-m", "docvo.cli", *RUN, "--out", str(out)])
    killed = kill_when(proc, out / "trajectory_doc.kitti.txt")
    assert killed, "the run finished before it could be killed"
    assert proc.returncode == -signal.SIGKILL
    assert_all_readable(out)
    partial = {f.name: f.read_text().splitlines() for f in out.glob("trajectory_*.txt")}
    assert partial and not (out / "metrics.json").exists()
    # Whether the kill hit a write is luck: plant the temporary such a kill leaves, and age it (and any
    # real one) past the sweep's threshold, as a rerun minutes later would find them.
    (out / ".trajectory_doc.kitti.txt.x1y2z3w4.tmp").write_text("half a fi")
    for tmp in out.glob(".*.tmp"):
        os.utime(tmp, (time.time() - 3600, time.time() - 3600))

    assert main([*RUN, "--out", str(out)]) == 0
    capsys.readouterr()
    assert assert_all_readable(out) == [], "the rerun sweeps stale temporaries"
    for name, lines in partial.items():
        final = (out / name).read_text().splitlines()
        assert len(final) == 40 and final[: len(lines)] == lines, name
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["results"]) == {"none", "doc"}


@pytest.mark.slow
def test_ctrl_c_exits_130_with_one_line_and_keeps_the_trajectory(tmp_path) -> None:
    """docvo run sent SIGINT (Ctrl-C) after its first DOC checkpoint: exit 130, one stderr line, no
    traceback, and the trajectory written so far (at least the 10 checkpointed frames) is readable."""
    out = tmp_path / "run"
    # 400 iterations a frame: the 30 frames after the checkpoint outlast a loaded machine's polling
    # delay (with 5, the run sometimes finished before SIGINT arrived)
    argv = RUN.copy()
    argv[argv.index("--iterations") + 1] = "400"
    proc = start(["-m", "docvo.cli", *argv, "--out", str(out)])
    deadline = time.monotonic() + 120
    while not (out / "trajectory_doc.kitti.txt").exists():
        assert proc.poll() is None and time.monotonic() < deadline, "the run ended before it could be interrupted"
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    proc.wait(60)
    err = proc.stderr.read().decode()
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["docvo: interrupted (trajectories written so far are kept)"]
    assert_all_readable(out)
    assert 10 <= len(read_kitti(out / "trajectory_doc.kitti.txt")) <= 40


#: The tiny preset at 32x96, a checkpoint every 2 steps, far more steps than the test waits for.
TRAINING = replace(sized(tiny(), 32, 96), steps=400, batch_size=2, lr=1e-3, log_every=1, checkpoint_every=2, val_every=0,
                   num_threads=1)


def test_killed_training_resumes_to_the_end(tmp_path) -> None:
    """Training (docvo train's ``train()``, on the in-memory stereo corridor with a checkpoint every 2
    steps, so no render and no 250-step wait) SIGKILLed after its first checkpoint: checkpoint.pt,
    config.json and history.json are readable, training resumes from the checkpointed step, and a
    restart without resume is refused instead of overwriting the checkpoint."""
    out = tmp_path / "train"
    code = (
        "import json\n"
        "from docvo.synthetic.stereo_corridor import StereoCorridor\n"
        "from docvo.training.config import TrainConfig\n"
        "from docvo.training.trainer import train\n"
        f"config = TrainConfig.from_dict(json.loads({json.dumps(TRAINING.to_dict())!r}))\n"
        f"train(config, [StereoCorridor(6)], {str(out)!r}, progress=False)\n"
    )
    proc = start(["-c", code])
    assert kill_when(proc, out / "checkpoint.pt"), proc.stderr.read().decode()[-2000:]
    assert_all_readable(out)

    step = int(load_checkpoint(out / "checkpoint.pt")["step"])
    assert 2 <= step < 400
    result = train(TRAINING, [StereoCorridor(6)], out, resume=True, progress=False, stop_at=step + 2)
    assert result.step == step + 2 and int(load_checkpoint(out / "checkpoint.pt")["step"]) == step + 2
    assert_all_readable(out)
    with pytest.raises(FileExistsError, match="checkpoint.pt exists"):  # a rerun without resume is refused, not clobbered
        train(TRAINING, [StereoCorridor(6)], out, progress=False)


@pytest.mark.gl
@pytest.mark.slow
def test_killed_study_leaves_readable_outputs_and_reruns_cleanly(tmp_path) -> None:
    """docvo study SIGKILLed as its first output (trials.csv) appears: what exists is readable; a rerun
    in the same directory completes with identical trials.csv."""
    out = tmp_path / "study"
    argv = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1",
            "--no-progress", "--out", str(out)]
    proc = start(["-m", "docvo.cli", *argv])
    if kill_when(proc, out / "trials.csv", timeout=300):
        assert_all_readable(out)
    first = (out / "trials.csv").read_bytes()
    assert main(argv) == 0
    assert_all_readable(out)
    assert (out / "trials.csv").read_bytes() == first and (out / "summary.json").is_file()
