"""The fall-back rule of docvo.correction.results (keep_initial_pose): where a correction fell back,
the result is the caller's own matrix, bit for bit, in the wider of the two dtypes; elsewhere the
correction's. (The testbed's use of it on a method's result: tests/correction/test_method_interface.py.)"""

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.results import keep_initial_pose
from docvo.geometry.se3 import pose_exp
from docvo.testing.strategies import pose_vectors

XI = torch.tensor([[0.3, -0.2, 0.1, 1.0, 2.0, -3.0], [0.0, 0.0, 3.1, 0.0, 1.0, 0.0]], dtype=torch.float64)


def test_keep_initial_pose_is_the_start_itself_not_its_round_trip():
    """Where every row fell back, the output equals the start bit for bit (no exp/log round trip)."""
    T0 = pose_exp(XI.float())
    T = keep_initial_pose(pose_exp(XI.float() + 0.02), T0, torch.tensor([True, True]))
    assert torch.equal(T, T0)


@given(xi=pose_vectors(), fell_back=st.lists(st.booleans(), min_size=3, max_size=3))
def test_each_row_is_the_start_where_it_fell_back_and_the_correction_elsewhere(xi, fell_back):
    """Row by row: ``T_init`` exactly where ``fell_back``, ``T`` exactly where not (rows never mix)."""
    T_init = pose_exp(torch.stack([xi, xi * 0.5, -xi]))
    T = pose_exp(torch.stack([xi, xi * 0.5, -xi]) + 0.01)
    out = keep_initial_pose(T, T_init, torch.tensor(fell_back))
    for b, kept in enumerate(fell_back):
        assert torch.equal(out[b], T_init[b] if kept else T[b])


@pytest.mark.parametrize("t_dtype, init_dtype", [(torch.float32, torch.float64), (torch.float64, torch.float32),
                                                 (torch.float32, torch.float32)])
def test_the_result_is_in_the_wider_dtype_so_a_float64_original_survives(t_dtype, init_dtype):
    """The output dtype is the promotion of both; a float64 start comes back unrounded, a float32
    correction is widened exactly."""
    T_init, T = pose_exp(XI).to(init_dtype), pose_exp(XI + 0.01).to(t_dtype)
    out = keep_initial_pose(T, T_init, torch.tensor([True, False]))
    assert out.dtype == torch.promote_types(t_dtype, init_dtype)
    assert torch.equal(out[0], T_init[0].to(out.dtype)) and torch.equal(out[1], T[1].to(out.dtype))


def test_fell_back_may_be_any_zero_one_tensor_of_shape_b():
    """``fell_back`` is read as bool: an integer 0/1 tensor selects the same rows as a bool one."""
    T_init, T = pose_exp(XI), pose_exp(XI + 0.01)
    assert torch.equal(keep_initial_pose(T, T_init, torch.tensor([1, 0])), keep_initial_pose(T, T_init, torch.tensor([True, False])))
