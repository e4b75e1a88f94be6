"""One rigidity tolerance for every precision (docvo.geometry.rigidity): the tensor check of the
correction's inputs and the numpy check of the file readers accept and refuse the same poses, in
float32 and float64."""

import numpy as np
import pytest
import torch
from hypothesis import given

from docvo.geometry.rigidity import RIGID_TOLERANCE, find_invalid_pose
from docvo.geometry.se3 import pose_exp
from docvo.geometry.validation import check_pose
from docvo.testing import strategies as sd


def _accepted_by_check_pose(T: np.ndarray, dtype: torch.dtype) -> bool:
    try:
        check_pose("T", torch.from_numpy(T[None]).to(dtype))
        return True
    except ValueError as e:
        assert "not a proper rotation" in str(e) and f"tolerance {RIGID_TOLERANCE:g}" in str(e)
        return False


@given(sd.pose_vectors())
def test_a_pose_printed_with_6_digits_or_cast_to_float32_is_rigid_everywhere(xi):
    """6 significant digits (a KITTI-style file) deviate by about 1e-6: accepted by both checks in
    both precisions (float64 was refused at 1e-8 before)."""
    T = np.array([float(f"{v:.6g}") for v in pose_exp(xi).numpy().ravel()]).reshape(4, 4)
    assert find_invalid_pose(T[None]) is None
    assert _accepted_by_check_pose(T, torch.float64) and _accepted_by_check_pose(T, torch.float32)


@pytest.mark.parametrize("scale", [1.002, 0.998, 0.5])
def test_a_scaled_rotation_block_is_refused_everywhere(scale):
    """A block scaled by 0.2 % (2e-3 > 1e-4) is refused by both checks in both precisions."""
    T = pose_exp(torch.tensor([0.3, -0.2, 0.1, 1.0, 2.0, 3.0], dtype=torch.float64)).numpy()
    T[:3, :3] *= scale
    assert find_invalid_pose(T[None]) is not None
    assert not _accepted_by_check_pose(T, torch.float64) and not _accepted_by_check_pose(T, torch.float32)


def test_a_reflection_is_refused_everywhere():
    T = np.diag([-1.0, 1.0, 1.0, 1.0])
    assert "det" in find_invalid_pose(T[None])[1]
    assert not _accepted_by_check_pose(T, torch.float64)
