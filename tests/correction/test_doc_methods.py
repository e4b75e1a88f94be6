"""DOC and DOC+ on the method interface (docvo.correction.doc_methods): each is refine_pair /
refine_triplet with its config, its poses re-evaluated in float64 from the refined pose vectors, the
fall-back flags passed on for the runner (which alone puts the caller's matrix back), and DOC+'s
first pair refined by DOC under DOC+'s name. (Through studies: tests/study/test_trials.py; through
a sequence run: tests/vo/test_pipeline.py.)"""

import pytest
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.doc_methods import DOCMethod, DOCPlusMethod
from docvo.correction.method_interface import PairInput, TripletInput, check_result, keep_initial
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_inverse
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

H, W = 16, 48
XI_GT = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.4], dtype=torch.float64)
NOISE = torch.tensor([[0.01, -0.01, 0.005, 0.03, -0.02, 0.02], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]], dtype=torch.float64)
FAST = DOCConfig(iterations=3, backend="autograd")


def _frames(n: int):
    """``n`` float32 frames of two planes (images, depths ``(1, C, H, W)``), ``K`` and the true relative poses."""
    K = default_intrinsics(H, W)
    poses = [pose_exp(XI_GT * i) for i in range(n)]
    rendered = [render_planes(two_planes(seed=4, near=2.0, far=5.0), T, K, H, W) for T in poses]
    rel = [(pose_inverse(a) @ b).float() for a, b in zip(poses, poses[1:])]
    return [r[0][None].float() for r in rendered], [r[1][None].float() for r in rendered], K.float(), rel


def _starts(T: torch.Tensor) -> torch.Tensor:
    return (pose_exp(NOISE) @ T.double()).float()


def test_doc_is_refine_pair_with_its_poses_in_float64():
    """DOCMethod's T is ``pose_exp`` of refine_pair's ``xi`` in float64, its history every iterate's
    pose, and its losses and flags refine_pair's own."""
    (ip, ic), (dp, dc), K, (T,) = _frames(2)
    T0 = _starts(T)
    out = DOCMethod(FAST)(PairInput(ip, ic, dp, dc, K, T0))
    ref = refine_pair(ip, ic, dp, dc, K, T0, FAST)
    assert out.T.dtype == torch.float64 and torch.equal(out.T, pose_exp(ref.xi.double()))
    assert out.history.shape == (FAST.iterations + 1, 2, 4, 4) and torch.equal(out.history, pose_exp(ref.xi_history.double()))
    for name in ("loss_history", "loss_initial", "loss", "best_iteration", "fell_back", "nonfinite"):
        assert torch.equal(getattr(out, name), getattr(ref, name)), name


def test_doc_plus_is_refine_triplet_with_both_poses_in_float64():
    """DOCPlusMethod returns the current pose as T and the re-refined previous pose as T_pp_prev,
    both ``pose_exp`` of refine_triplet's pose vectors in float64; its history is the current pose's."""
    images, depths, K, (T_pp_prev, T_prev_cur) = _frames(3)
    A, B = _starts(T_pp_prev), _starts(T_prev_cur)
    out = DOCPlusMethod(FAST)(TripletInput(tuple(images), tuple(depths), K, A, B))
    ref = refine_triplet(*images, *depths, K, A, B, FAST)
    assert torch.equal(out.T, pose_exp(ref.xi_cur.double())) and torch.equal(out.T_pp_prev, pose_exp(ref.xi_prev.double()))
    assert torch.equal(out.history, pose_exp(ref.xi_history[..., 6:].double()))
    assert torch.equal(out.fell_back, ref.fell_back)


def test_a_fallen_back_row_is_flagged_not_replaced():
    """With no iteration every row falls back; the method says so and leaves the caller's matrix to
    the runner (its T is the float64 ``exp`` of the start's pose vector, not the start itself)."""
    (ip, ic), (dp, dc), K, (T,) = _frames(2)
    T0 = _starts(T)
    out = DOCMethod(DOCConfig(iterations=0, backend="autograd"))(PairInput(ip, ic, dp, dc, K, T0))
    assert out.fell_back.all() and out.T.dtype == torch.float64
    assert torch.allclose(out.T, T0.double(), atol=1e-6)


@pytest.mark.parametrize("optimizer", ["adam", "gauss-newton"])
def test_zero_iterations_return_the_start(optimizer):
    """``iterations=0`` (issue 37, class 4; a regression): DOC's result passes the interface's check
    with a history of the start alone, ``(1, B, 4, 4)``, DOC+'s history is as short, and what a
    runner keeps is the caller's own initial matrices, bit for bit (the current pose and DOC+'s
    previous pose).  (DOC+ through the study's check and the run: tests/reliability/test_reliability_silent_outputs.py.)"""
    config = DOCConfig(iterations=0, backend="autograd", optimizer=optimizer)
    images, depths, K, (T_pp_prev, T_prev_cur) = _frames(3)
    A, B = _starts(T_pp_prev), _starts(T_prev_cur)
    doc, _ = check_result("doc", DOCMethod(config)(PairInput(*images[1:], *depths[1:], K, B)), 2)
    doc_plus = DOCPlusMethod(config)(TripletInput(tuple(images), tuple(depths), K, A, B))
    for result in (doc, doc_plus):
        assert result.history.shape == (1, 2, 4, 4) and result.loss_history.shape == (1, 2)
        assert (result.best_iteration == 0).all() and result.fell_back.all()
    assert torch.equal(keep_initial(doc, B).T, B.double())
    kept = keep_initial(doc_plus, B, A)
    assert torch.equal(kept.T, B.double()) and torch.equal(kept.T_pp_prev, A.double())


def test_doc_plus_first_pair_is_doc_with_its_config_and_name():
    """A sequence's first pair, which has no third frame, goes to DOC with DOC+'s config, under DOC+'s name."""
    method = DOCPlusMethod(FAST, name="doc+gauss")
    first = method.first_pair
    assert isinstance(first, DOCMethod) and first.config == FAST and first.name == "doc+gauss" and first.kind == "pair"
    assert (DOCMethod().name, DOCMethod().kind, DOCPlusMethod().name, DOCPlusMethod().kind) == ("doc", "pair", "doc+", "triplet")
