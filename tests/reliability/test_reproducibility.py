"""Reproducibility: the same command with the same seed twice gives identical outputs.

Byte equality for every file (trajectories, PNG figures, point clouds, rendered images and depth,
study CSVs), except wall-clock measurements, which are removed before comparing the JSON documents
that hold them (``seconds``, ``fps``, ``*_per_s*``).  A changed seed must change the results (so the
comparison is not vacuous).  Same machine, same library versions: that is the promise
(docs/CONVENTIONS.md, seeds); across machines or BLAS/numba builds float round-off may differ.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from docvo.cli import main
from docvo.networks.checkpoint import load_checkpoint
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.training.config import sized, tiny
from docvo.training.trainer import train

TIMING_KEYS = ("seconds", "fps", "images_per_s", "trial_iterations_per_second")


def without_timing(obj):
    """``obj`` with every wall-clock entry removed, recursively."""
    if isinstance(obj, dict):
        return {k: without_timing(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj


def assert_same_outputs(a: Path, b: Path, timed: set[str] = frozenset(), skip: str | None = None) -> int:
    """Every file of ``a`` equals its namesake in ``b`` byte for byte (``timed`` JSON files: after removing
    timing entries; files under the folder ``skip``: only present in both).  Returns the number of files compared."""
    names = sorted(p.relative_to(a).as_posix() for p in a.rglob("*") if p.is_file())
    assert names == sorted(p.relative_to(b).as_posix() for p in b.rglob("*") if p.is_file())
    if skip is not None:
        names = [n for n in names if not n.startswith(f"{skip}/")]
    for name in names:
        if name in timed:
            assert without_timing(json.loads((a / name).read_text())) == without_timing(json.loads((b / name).read_text())), name
        else:
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
    return len(names)


RUN = ["run", "analytic", "--frames", "8", "--working-size", "48x16", "--iterations", "5", "--no-progress",
       "--lengths", "2", "4", "--error-map-frames", "1", "--map-stride", "4"]


def test_run_twice_gives_identical_outputs(tmp_path, capsys) -> None:
    """docvo run (none, DOC, DOC+) twice with seed 3: identical trajectories, metrics (less timing),
    figures and point clouds; seed 4 gives other initial poses (so the comparison is not vacuous)."""
    for name, seed in (("a", "3"), ("b", "3")):
        assert main([*RUN, "--seed", seed, "--out", str(tmp_path / name)]) == 0
    assert main([*RUN, "--seed", "4", "--method", "none", "--error-map-frames", "0", "--out", str(tmp_path / "c")]) == 0
    capsys.readouterr()
    n = assert_same_outputs(tmp_path / "a", tmp_path / "b", timed={"metrics.json"})
    assert n == 20  # 8 trajectory files, metrics.json, the run manifest, 2 plots, 2 error maps (DOC, DOC+), 3 maps x (ply, png)
    f = "trajectory_none.kitti.txt"
    assert (tmp_path / "a" / f).read_bytes() != (tmp_path / "c" / f).read_bytes()


@pytest.mark.gl
def test_render_twice_gives_identical_sequences(tmp_path, capsys) -> None:
    """docvo render twice with one seed: every image, depth map, mask, flow, pose and calibration file
    and the metadata are byte-identical."""
    argv = ["render", "--scene", "boxes", "--frames", "3", "--size", "32x16", "--seed", "5"]
    for name in ("a", "b"):
        assert main([*argv, "--out", str(tmp_path / name)]) == 0
    capsys.readouterr()
    assert assert_same_outputs(tmp_path / "a", tmp_path / "b") >= 20


def test_training_twice_gives_identical_weights(tmp_path) -> None:
    """Three training steps twice with one seed (the analytic stereo corridor): identical weights and
    loss history (less the images/s rate)."""
    config = replace(sized(tiny(), 32, 96), steps=3, batch_size=2, lr=1e-3, log_every=1, checkpoint_every=0, val_every=0,
                     num_threads=1, seed=11)
    runs = [train(config, [StereoCorridor(5)], tmp_path / name, progress=False) for name in ("a", "b")]
    assert without_timing(runs[0].history) == without_timing(runs[1].history)
    ca, cb = (load_checkpoint(tmp_path / name / "networks.pt") for name in ("a", "b"))
    for key in ("depth_state", "pose_state"):
        assert ca[key].keys() == cb[key].keys()
        assert all(torch.equal(ca[key][k], cb[key][k]) for k in ca[key])


@pytest.mark.gl
@pytest.mark.slow
def test_study_twice_gives_identical_csvs(tmp_path, capsys) -> None:
    """docvo study (basin, toy size) twice: identical trials.csv, perturbations, summary.json,
    summary.md and plots; timings.json equal less its timing (the cell store holds each cell's wall
    time, so only its presence is compared)."""
    argv = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1",
            "--no-progress"]
    for name in ("a", "b"):
        assert main([*argv, "--out", str(tmp_path / name)]) == 0
    capsys.readouterr()
    assert assert_same_outputs(tmp_path / "a", tmp_path / "b", timed={"timings.json"}, skip="cells") >= 8
