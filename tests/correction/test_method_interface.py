"""The method interface's testbed rules (docvo.correction.method_interface): a result's poses are
checked by docvo's one rigidity rule, and where a method falls back the caller's own matrices are
put back bit for bit (keep_initial, the rule of docvo.correction.results.keep_initial_pose, whose own
tests are in tests/correction/test_results.py)."""

import pytest
import torch

from docvo.correction.method_interface import MethodResult, check_result, keep_initial
from docvo.geometry.rigidity import RIGID_TOLERANCE
from docvo.geometry.se3 import pose_exp

XI = torch.tensor([[0.3, -0.2, 0.1, 1.0, 2.0, -3.0], [0.0, 0.0, 3.1, 0.0, 1.0, 0.0]], dtype=torch.float64)


def test_keep_initial_puts_the_callers_float64_matrices_back_where_the_method_fell_back():
    T_init = pose_exp(XI)                                   # the caller's float64 originals
    returned = pose_exp(XI.float() + 0.01)                  # what a float32 method made of them
    out = keep_initial(MethodResult(T=returned, T_pp_prev=returned, fell_back=torch.tensor([True, False])),
                       T_init, T_pp_prev_init=T_init)
    assert out.T.dtype == torch.float64
    assert torch.equal(out.T[0], T_init[0]) and torch.equal(out.T[1], returned[1].double())
    assert torch.equal(out.T_pp_prev[0], T_init[0]) and torch.equal(out.T_pp_prev[1], returned[1].double())


def test_a_result_without_fell_back_is_returned_as_it_is():
    r = MethodResult(T=pose_exp(XI))
    assert keep_initial(r, pose_exp(XI + 0.1)) is r


@pytest.mark.parametrize("excess, valid", [(0.5, True), (3.0, False), (9.0, False)])
def test_check_result_uses_the_one_tolerance(excess, valid):
    """A rotation block scaled by ``s = 1 + excess * tol / 3`` has ``|det R - 1| ~ excess * tol``: it
    passes iff ``excess <= 1`` (the interface allowed 1e-3, ten times the tolerance of every other
    pose, before)."""
    T = pose_exp(XI[:1]).clone()
    T[:, :3, :3] *= 1 + excess * RIGID_TOLERANCE / 3
    _, ok = check_result("m", MethodResult(T=T), 1)
    assert ok.tolist() == [valid]
