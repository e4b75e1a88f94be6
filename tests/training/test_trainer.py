"""Training (docvo.training.trainer): deterministic batches, and short runs of the tiny configuration on
analytic frames (the loss falls, supervision fits, a resumed run equals an uninterrupted one)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from docvo.networks.checkpoint import load_checkpoint, load_networks
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.training.trainer import CHECKPOINT, NETWORKS, batch_indices, train


def test_batch_indices_deterministic_epochs() -> None:
    first_epoch = batch_indices(0, 4, 4, seed=5)
    assert sorted(first_epoch) == [0, 1, 2, 3]
    assert batch_indices(3, 4, 4, seed=5) == batch_indices(3, 4, 4, seed=5)
    assert batch_indices(0, 4, 4, seed=5) != batch_indices(0, 4, 4, seed=6) or batch_indices(1, 4, 4, 5) != batch_indices(1, 4, 4, 6)


def test_tiny_training_loss_falls(sequence: StereoCorridor, val_sequence: StereoCorridor, make_config, tmp_path: Path) -> None:
    """60 steps, batch 2, on 4 target frames: the mean total loss of the last 10 steps is at least 15%
    below that of the first 10 (measured: 0.290 -> 0.232, falling steadily), and so is the
    photometric term alone (not just the mask regulariser)."""
    result = train(make_config(steps=60), [sequence], tmp_path, val_sequences=[val_sequence], progress=False)
    total = [h["total"] for h in result.history]
    photo = [h["photometric"] for h in result.history]
    assert len(total) == 60 and all(torch.isfinite(torch.tensor(total)))
    first, last = sum(total[:10]) / 10, sum(total[-10:]) / 10
    assert last < 0.85 * first, (first, last)
    assert sum(photo[-10:]) < 0.85 * sum(photo[:10])
    assert [h["lr"] for h in result.history][44:46] == [pytest.approx(1e-3), pytest.approx(1e-4)]  # drop for the last quarter
    val = result.val_history[-1]
    assert val["step"] == 60 and {"val_total", "val_abs_rel", "val_pose_t_rmse_m"} <= set(val)
    assert (tmp_path / NETWORKS).exists() and (tmp_path / "history.json").exists()
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["config"]["seed"] == 0 and config["config"]["steps"] == 60
    d, p = load_networks(tmp_path / NETWORKS)
    assert d.config == result.depth_net.config


def test_supervised_option_fits_ground_truth(sequence: StereoCorridor, make_config, tmp_path: Path) -> None:
    result = train(make_config(steps=25, supervision="supervised"), [sequence], tmp_path, progress=False)
    dsup = [h["depth_sup"] for h in result.history]
    psup = [h["pose_sup"] for h in result.history]
    assert dsup[0] > 0 and psup[0] > 0
    assert sum(dsup[-5:]) < 0.8 * sum(dsup[:5])


def test_resume_matches_uninterrupted_run(sequence: StereoCorridor, make_config, tmp_path: Path) -> None:
    """Interrupt after 5 of 8 steps (lr drop at step 6), resume: same step count, same per-step losses and
    the same final parameters as one uninterrupted run (to float round-off)."""
    cfg = make_config(steps=8)
    full = train(cfg, [sequence], tmp_path / "full", progress=False)
    part = train(cfg, [sequence], tmp_path / "part", progress=False, stop_at=5)
    assert part.step == 5 and load_checkpoint(tmp_path / "part" / CHECKPOINT)["step"] == 5
    with pytest.raises(FileExistsError):
        train(cfg, [sequence], tmp_path / "part", progress=False)
    with pytest.raises(ValueError, match="different configuration"):
        train(replace(cfg, lr=1e-2), [sequence], tmp_path / "part", progress=False, resume=True)
    resumed = train(cfg, [sequence], tmp_path / "part", progress=False, resume=True)
    assert resumed.step == 8
    assert [h["step"] for h in resumed.history] == list(range(1, 9))
    assert [h["total"] for h in resumed.history] == pytest.approx([h["total"] for h in full.history], rel=1e-5)
    for a, b in zip(full.depth_net.state_dict().values(), resumed.depth_net.state_dict().values()):
        assert torch.allclose(a.float(), b.float(), atol=1e-6)
    for a, b in zip(full.pose_net.parameters(), resumed.pose_net.parameters()):
        assert torch.allclose(a, b, atol=1e-6)
