"""docvo.correction.problem: the DOC and DOC+ structures say which warps, poses and weights the energy has."""

import torch

from docvo.correction.problem import pair_problem, triplet_problem
from docvo.geometry.se3 import pose_exp, pose_inverse


def _x(P: int) -> torch.Tensor:
    return torch.linspace(-0.2, 0.3, 2 * 6 * P, dtype=torch.float64).reshape(2, 6 * P)


def test_doc_has_the_forward_and_backward_warp_of_one_pose():
    """DOC: warps prev<-cur with T_prev_cur = exp(xi) and cur<-prev with its inverse, weight 1."""
    problem = pair_problem()
    assert (problem.frames, problem.poses, problem.size) == (2, 1, 6)
    assert [(w.src, w.tgt, w.inverse, w.weight) for w in problem.warps] == [(0, 1, False, 1.0), (1, 0, True, 1.0)]
    x = _x(1)
    T = pose_exp(x)
    got = problem.warp_transforms(x)
    assert torch.equal(got[0], T) and torch.equal(got[1], pose_inverse(T))


def test_doc_plus_composes_the_far_pose_and_weights_the_pairs():
    """DOC+: (i-1, i) with T_21 = exp(xi_cur), weight alpha; (i-2, i) with T_20 = T_10 T_21, weight
    1 - alpha; each with its inverse; the previous pose has rate scale prev_rate_scale."""
    problem = triplet_problem(0.8, 0.1)
    assert (problem.frames, problem.poses, problem.size, problem.rate_scales) == (3, 2, 12, (0.1, 1.0))
    assert [(w.src, w.tgt, w.inverse) for w in problem.warps] == [(1, 2, False), (2, 1, True), (0, 2, False), (2, 0, True)]
    assert [w.weight for w in problem.warps] == [0.8, 0.8, 1 - 0.8, 1 - 0.8]
    x = _x(2)
    T_10, T_21 = pose_exp(x[:, :6]), pose_exp(x[:, 6:])
    expected = [T_21, pose_inverse(T_21), T_10 @ T_21, pose_inverse(T_10 @ T_21)]
    for got, want in zip(problem.warp_transforms(x), expected):
        assert torch.equal(got, want)


def test_combine_sums_each_pair_then_weights_it():
    """combine = sum_l w_l (e_fwd + e_bwd), the pair summed first."""
    e = [torch.tensor([1.0, 2.0]), torch.tensor([3.0, 5.0]), torch.tensor([7.0, 11.0]), torch.tensor([13.0, 17.0])]
    assert torch.equal(pair_problem().combine(e[:2]), e[0] + e[1])
    assert torch.equal(triplet_problem(0.25, 0.1).combine(e), 0.25 * (e[0] + e[1]) + 0.75 * (e[2] + e[3]))
