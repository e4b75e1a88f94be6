"""docvo.data.sequence: the shared frame checks and re-basing a trajectory on its first pose."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from docvo.data.sequence import check_frame_image, check_frame_index
from docvo.geometry.trajectory import rebase_to_first
from sim.sequence import rebase


def random_poses(n: int, seed: int) -> np.ndarray:
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=seed).as_matrix()
    T[:, :3, 3] = np.random.default_rng(seed).normal(scale=3.0, size=(n, 3))
    return T


@pytest.mark.parametrize("seed", [0, 1])
def test_rebase_puts_the_first_pose_at_the_identity_and_keeps_relative_motion(seed):
    """First pose exactly I, every relative pose inv(T_i) T_j kept, and bit-identical to sim's twin."""
    T = random_poses(6, seed)
    out = rebase_to_first(T)
    assert np.array_equal(out[0], np.eye(4))
    assert np.allclose(np.linalg.inv(out[2]) @ out[5], np.linalg.inv(T[2]) @ T[5], atol=1e-12)
    assert np.array_equal(out, rebase(T)), "docvo's and sim's rebase are one formula"


@pytest.mark.parametrize("i, first, ok", [(0, 0, True), (2, 0, True), (3, 0, False), (-1, 0, False), (True, 0, False),
                                          (np.int64(1), 0, True), (1.0, 0, False), (0, 1, False), (1, 1, True)])
def test_frame_index_is_an_int_in_range(i, first, ok):
    if ok:
        assert check_frame_index(i, 3, first) == int(i)
    else:
        with pytest.raises(IndexError, match=f"out of range \\[{first}, 2\\]"):
            check_frame_index(i, 3, first)


def test_pair_index_message_says_what_a_pair_is():
    with pytest.raises(IndexError, match=r"pair index \(i >= 1: frame i against frame i-1\) 0"):
        check_frame_index(0, 3, first=1)


@pytest.mark.parametrize("image, message", [
    (np.zeros((4, 5, 3), np.float32), "expected an"),
    (np.zeros((4, 6, 3), np.uint8), "divide 8-bit images by 255"),
    (np.full((4, 6, 3), np.nan, np.float32), "72 non-finite"),
])
def test_frame_image_problems_are_named(image, message):
    with pytest.raises(ValueError, match=f"image of frame 3: .*{message}"):
        check_frame_image(image, (6, 4), "image of frame 3")
