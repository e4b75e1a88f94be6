"""docvo.data.resize: a sequence at another resolution keeps the half-pixel rule for K, never blends
depth or masks, and checks each frame at its stored size."""

from __future__ import annotations

import numpy as np
import pytest

from docvo.data.resize import ResizedSequence, at_resolution, resize_image, resize_nearest, scaled_intrinsics
from docvo.synthetic.corridor import corridor_sequence


@pytest.fixture(scope="module")
def corridor():
    return corridor_sequence(3, (64, 32), seed=0)


def test_same_size_is_the_sequence_itself(corridor):
    assert at_resolution(corridor, None) is corridor and at_resolution(corridor, (64, 32)) is corridor


def test_half_size_view(corridor):
    """K follows u' = (u + 0.5) s - 0.5; poses and meta are the base's; depth values are source values."""
    half = at_resolution(corridor, (32, 16))
    assert isinstance(half, ResizedSequence) and half.size == (32, 16) and len(half) == 3
    K = corridor.K
    assert np.allclose(half.K[0], [K[0, 0] / 2, 0.0, (K[0, 2] + 0.5) / 2 - 0.5])
    assert half.poses is corridor.poses and half.meta is corridor.meta
    assert half.image(1).shape == (16, 32, 3)
    d = half.depth(1)
    assert d.shape == (16, 32) and np.isin(d, corridor.depth(1)).all(), "nearest: no blended depth"


def test_nearest_keeps_dtype_and_values():
    mask = np.zeros((4, 6), bool)
    mask[1:3, 2:5] = True
    out = resize_nearest(mask, (12, 8))
    assert out.dtype == bool and out.sum() == 4 * mask.sum()
    assert resize_nearest(mask, (6, 4)) is mask


def test_image_shrinks_by_area_average():
    img = np.zeros((2, 2, 3), np.float32)
    img[0, 0] = 1.0
    assert np.allclose(resize_image(img, (1, 1)), 0.25)


def test_scaled_intrinsics_round_trip():
    K = np.array([[100.0, 0.0, 31.5], [0.0, 90.0, 15.5], [0.0, 0.0, 1.0]])
    assert np.allclose(scaled_intrinsics(scaled_intrinsics(K, (64, 32), (16, 8)), (16, 8), (64, 32)), K)


def test_wrong_size_frames_are_refused_before_resizing(corridor):
    class Wrong:
        K, size, poses, meta = corridor.K, (64, 32), None, {}

        def __len__(self):
            return 1

        def image(self, i):
            return np.zeros((30, 64, 3), np.float32)

    with pytest.raises(ValueError, match=r"image of frame 0: expected an \(H, W, 3\) = \(32, 64, 3\)"):
        ResizedSequence(Wrong(), (32, 16)).image(0)
    with pytest.raises(ValueError, match="working size"):
        ResizedSequence(corridor, (0, 16))
