"""FrameTriplets (docvo.training.dataset): items, ground-truth conventions and resizing, on analytic stereo frames."""

from __future__ import annotations

import pytest
import torch
from torch.utils.data import default_collate

from docvo.correction.photometric import l1_error
from docvo.data.layouts import open_sequence
from docvo.data.resize import resize_image, resize_nearest, scaled_intrinsics
from docvo.geometry.warp import inverse_warp
from docvo.synthetic.corridor import corridor_sequence
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.testing.dataset_layouts import write_euroc, write_tum_rgbd
from docvo.training.dataset import FrameTriplets
from docvo.training.losses import stereo_transform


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


@pytest.mark.parametrize("layout", ["tum-rgbd", "euroc"])
def test_a_monocular_dataset_directory_gives_items_without_a_stereo_partner(tmp_path, layout) -> None:
    """TUM RGB-D and EuRoC (cam0) directories, as open_sequence reads them, train monocularly: no
    right image (has_right False, zeros), their depth where they have it, their poses."""
    seq = corridor_sequence(6, (96, 32))
    (write_tum_rgbd if layout == "tum-rgbd" else write_euroc)(seq, tmp_path / "s")
    item = FrameTriplets([open_sequence(tmp_path / "s")], 32, 96)[0]
    assert not item["has_right"] and not item["right"].any() and item["baseline"] == 0
    assert bool(item["has_depth"]) == (layout == "tum-rgbd") and item["has_pose"]
