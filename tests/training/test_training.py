"""Dataset conventions, losses, and short training runs of the tiny configuration on analytic frames."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import torch
from torch.utils.data import default_collate

from docvo.correction.photometric import l1_error
from docvo.data.resize import resize_image, resize_nearest, scaled_intrinsics
from docvo.geometry.warp import inverse_warp
from docvo.networks.checkpoint import load_checkpoint, load_networks
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.training.dataset import FrameTriplets
from docvo.training.losses import explainability_regulariser, min_reprojection_error, stereo_transform
from docvo.training.trainer import CHECKPOINT, NETWORKS, batch_indices, train


def mean_l1(warped: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> float:
    return float((l1_error(warped, target) * valid).sum() / valid.sum())


def test_dataset_items_and_ground_truth_conventions() -> None:
    """At 64x192 the exact depth and poses reproduce the target to bilinear-resampling error (~0.016
    mean L1; it halves with each doubling of the resolution), while a wrong-sign baseline gives ~0.08."""
    sequence = StereoCorridor(n=4, H=64, W=192)
    ds = FrameTriplets([sequence], 64, 192)
    assert len(ds) == len(sequence) - 2
    b = default_collate([ds[0], ds[1]])
    assert b["cur"].shape == (2, 3, 64, 192) and b["K"].shape == (2, 3, 3) and b["depth"].shape == (2, 1, 64, 192)
    assert b["has_right"].all() and b["has_depth"].all() and b["has_pose"].all()
    # Ground-truth depth and poses reproduce the target from each source (exact analytic scene).
    checks = [
        (b["prev"], b["T_prev_cur"]),
        (b["next"], torch.linalg.inv(b["T_cur_next"])),
        (b["right"], stereo_transform(b["baseline"])),  # right camera at +x: translation (-b, 0, 0)
    ]
    for src, T in checks:
        warped, valid = inverse_warp(src, b["depth"], T, b["K"])
        assert valid.float().mean() > 0.5
        assert mean_l1(warped, b["cur"], valid) < 0.02
    # A wrong-sign baseline does not.
    warped, valid = inverse_warp(b["right"], b["depth"], stereo_transform(-b["baseline"]), b["K"])
    assert mean_l1(warped, b["cur"], valid) > 0.05


def test_dataset_resizes_and_scales_intrinsics(sequence: StereoCorridor) -> None:
    ds = FrameTriplets([sequence], 16, 48)
    item = ds[0]
    assert item["cur"].shape == (3, 16, 48) and item["depth"].shape == (1, 16, 48)
    K = torch.as_tensor(sequence.K)
    assert item["K"][0, 0] == pytest.approx(float(K[0, 0]) / 2)
    assert item["K"][0, 2] == pytest.approx((float(K[0, 2]) + 0.5) / 2 - 0.5)


def test_dataset_resizes_by_the_pipelines_rules() -> None:
    """Training frames equal :mod:`docvo.data.resize`'s, also where one side shrinks and the other
    grows (area averaging, as at inference), so the networks train on what the pipeline feeds them."""
    sequence = StereoCorridor(n=3, H=32, W=96)
    for h, w in ((16, 48), (16, 192), (64, 48)):
        item = FrameTriplets([sequence], h, w)[0]
        assert torch.equal(item["cur"], torch.from_numpy(resize_image(sequence.image(1), (w, h))).permute(2, 0, 1))
        assert torch.equal(item["depth"][0], torch.from_numpy(resize_nearest(sequence.depth(1), (w, h))))
        assert torch.equal(item["K"], torch.from_numpy(scaled_intrinsics(sequence.K, (96, 32), (w, h))).float())


def test_min_reprojection_ignores_invalid_sources() -> None:
    target = torch.rand(1, 3, 8, 8)
    depth = torch.full((1, 1, 8, 8), 2.0)
    K = torch.tensor([[8.0, 0, 3.5], [0, 8.0, 3.5], [0, 0, 1]])[None]
    eye = torch.eye(4)[None]
    far = eye.clone()
    far[0, 0, 3] = 100.0  # everything lands outside the image
    err, valid = min_reprojection_error(target, [(torch.rand(1, 3, 8, 8), far, torch.tensor([True])),
                                                 (target, eye, torch.tensor([True]))], depth, K, 0.85)
    assert valid.all() and err.abs().max() < 1e-5  # the identity source wins everywhere
    err, valid = min_reprojection_error(target, [(target, eye, torch.tensor([False]))], depth, K, 0.85)
    assert not valid.any() and (err == 0).all()


def test_explainability_regulariser_pulls_towards_one() -> None:
    assert explainability_regulariser(torch.ones(1, 1, 4, 4)) == pytest.approx(0.0, abs=1e-6)
    assert explainability_regulariser(torch.full((1, 1, 4, 4), 0.5)) == pytest.approx(0.6931, abs=1e-4)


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
