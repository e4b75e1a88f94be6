"""The method properties of the packaged suite (docvo.testing.method_properties), each checked on a
method that has it and one that lacks it: the check passes on the first and fails on the second with
the measured values (an analytic corridor pair with exact depth; no rendering)."""

import pytest
import torch

from docvo.correction.method_interface import MethodResult
from docvo.geometry.se3 import pose_exp
from docvo.study.cases import pair_from_sequence
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.method_properties import check_energy_not_increased, check_fixed_point, check_rotation_halved, corrected
from docvo.testing.rendered import RenderedPair


class Returns:
    """A pair method that returns ``f(T_init, T_gt)`` for every hypothesis."""

    kind = "pair"

    def __init__(self, name, f, T_gt):
        self.name, self.f, self.T_gt = name, f, T_gt

    def __call__(self, x):
        return MethodResult(T=self.f(x.T_init, self.T_gt.expand_as(x.T_init)).contiguous())


def moved(T, xi):
    """``T @ exp(xi)`` for the twist ``xi`` (rotation vector in rad, translation in m)."""
    return (T.double() @ pose_exp(torch.tensor([xi], dtype=torch.float64))).float()


@pytest.fixture(scope="module")
def pair():
    seq = corridor_sequence(n_frames=3, size=(64, 24))
    return RenderedPair("analytic-corridor", 0, 2, pair_from_sequence(seq, 2), (0.006, 0.0, 0.0, 0.0, 0.0, 0.0))


def test_fixed_point(pair):
    """Staying at the start passes; moving 1 deg away from the truth fails naming how far it moved."""
    T_gt = pair.problem.T_gt
    check_fixed_point(Returns("stay", lambda T, _: T, T_gt), pair)
    with pytest.raises(AssertionError, match="started at the truth moved 1.000 deg"):
        check_fixed_point(Returns("drift", lambda T, _: moved(T, [0.01745329, 0, 0, 0, 0, 0]), T_gt), pair)


def test_energy_not_increased(pair):
    """Returning the start passes (equal energy); jumping half a metre sideways raises the energy and fails."""
    T_gt = pair.problem.T_gt
    check_energy_not_increased(Returns("stay", lambda T, _: T, T_gt), pair)
    with pytest.raises(AssertionError, match="raised the DOC energy"):
        check_energy_not_increased(Returns("jump", lambda T, _: moved(T, [0, 0, 0, 0.5, 0, 0]), T_gt), pair)


def test_rotation_halved(pair):
    """The truth halves any rotation error; staying at the start does not."""
    T_gt = pair.problem.T_gt
    check_rotation_halved(Returns("oracle", lambda _, G: G, T_gt), pair)
    with pytest.raises(AssertionError, match="reduced a 0.344 deg rotation error only to 0.344 deg"):
        check_rotation_halved(Returns("stay", lambda T, _: T, T_gt), pair)


def test_a_non_rigid_result_fails_every_check(pair):
    """A scaled rotation is no pose: :func:`corrected` fails naming the method."""
    scaled = Returns("scaled", lambda T, _: torch.cat([torch.cat([1.1 * T[:, :3, :3], T[:, :3, 3:]], 2), T[:, 3:]], 1), pair.problem.T_gt)
    with pytest.raises(AssertionError, match="'scaled' returned a non-finite or non-rigid pose"):
        corrected(scaled, pair.input())
