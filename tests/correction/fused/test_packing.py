"""The fused kernels' frame layout (docvo.correction.fused.packing.FusedFrames): a frame that every
batch element shares (a broadcast batch-1 input) is packed once, a frame that differs per element
once per element; frames without explainability read the all-ones plane 0; the planes hold the
image and depth themselves, with grid_sample's zero border; 1 to 3 channels only."""

import pytest
import torch

pytest.importorskip("numba")

from docvo.correction.energy import Frame  # noqa: E402
from docvo.correction.fused.packing import FusedFrames  # noqa: E402

B, C, H, W = 3, 3, 2, 4
K = torch.tensor([[4.0, 0.0, 1.5], [0.0, 4.0, 0.5], [0.0, 0.0, 1.0]], dtype=torch.float64).expand(B, 3, 3)


def _frame(shared: bool, explain: bool, channels: int = C) -> Frame:
    n = 1 if shared else B
    image = torch.rand(n, channels, H, W, dtype=torch.float64).expand(B, -1, -1, -1)
    depth = (1.0 + torch.rand(n, 1, H, W, dtype=torch.float64)).expand(B, -1, -1, -1)
    mask = torch.rand(n, 1, H, W, dtype=torch.float64).expand(B, -1, -1, -1) if explain else None
    return Frame(image, depth, mask, K)


def test_a_shared_frame_is_packed_once_and_a_batch_frame_per_element():
    """A broadcast frame is plane 0 for every element, a batch frame planes 1..B; the shared frame's
    mask is plane 1 of the explainability planes, the maskless frame reads the ones of plane 0."""
    shared, batch = _frame(True, explain=True), _frame(False, explain=False)
    packed = FusedFrames([shared, batch], K)
    assert packed.index == [[0, 0, 0], [1, 2, 3]] and packed.src.shape[0] == packed.tgt.shape[0] == 4
    assert packed.explain_index == [[1, 1, 1], [0, 0, 0]] and torch.equal(torch.from_numpy(packed.explain[0]),
                                                                          torch.ones(H, W, dtype=torch.float64))


def test_the_planes_hold_the_image_and_depth_with_a_zero_border():
    """Targets are ``(depth, image)`` planes; sources interleave ``(image, depth)`` per pixel with a
    zero row and column appended; ``kinv`` is ``K^-1``."""
    f = _frame(False, explain=False)
    packed = FusedFrames([f], K)
    tgt = torch.from_numpy(packed.tgt)
    assert torch.equal(tgt[:, 0], f.depth[:, 0]) and torch.equal(tgt[:, 1:], f.image)
    src = torch.from_numpy(packed.src).reshape(B, H + 1, W + 1, 4)
    assert torch.equal(src[:, :H, :W, :3], f.image.permute(0, 2, 3, 1)) and torch.equal(src[:, :H, :W, 3], f.depth[:, 0])
    assert not src[:, H].any() and not src[:, :, W].any()
    assert torch.allclose(torch.from_numpy(packed.kinv) @ K, torch.eye(3, dtype=torch.float64).expand(B, 3, 3))


def test_four_channels_are_refused():
    """The source planes hold 3 channels and depth: a fourth channel is a ValueError saying so."""
    with pytest.raises(ValueError, match="1 to 3 image channels, got 4"):
        FusedFrames([_frame(True, explain=False, channels=4)], K)
