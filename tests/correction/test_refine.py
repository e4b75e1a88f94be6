"""Contracts of docvo.correction.refine on tiny renderer-free scenes (two textured planes): what
refine_pair and refine_triplet return, for which inputs, in which types.

The optimisation's properties over random problems (never above the start, batch independence, the
bad-input messages) are in tests/property/test_refine_properties.py."""

from __future__ import annotations

import pytest
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.correction.results import CorrectionResult, TripletResult
from docvo.geometry.se3 import pose_exp, pose_inverse
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

H, W = 24, 64
#: The second camera's pose vector ``(r, t)``, and a perturbation of it per batch row.
XI_GT = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.4], dtype=torch.float64)
NOISE = torch.tensor([[0.01, -0.01, 0.005, 0.03, -0.02, 0.02], [-0.005, 0.01, 0.0, -0.02, 0.03, -0.03]], dtype=torch.float64)
FAST = DOCConfig(iterations=5, backend="autograd")


def _frames(dtype: torch.dtype, n: int = 2) -> tuple[list[torch.Tensor], list[torch.Tensor], torch.Tensor, list[torch.Tensor]]:
    """``n`` frames of two planes seen from ``pose_exp(i XI_GT)``: images ``(1, 3, H, W)``, depths
    ``(1, 1, H, W)``, ``K (3, 3)`` and the true ``T_{i-1<-i}`` (4, 4), in ``dtype``."""
    K = default_intrinsics(H, W)
    planes = two_planes(seed=4, near=2.0, far=5.0)
    poses = [pose_exp(XI_GT * i) for i in range(n)]
    rendered = [render_planes(planes, T, K, H, W) for T in poses]
    images = [r[0][None].to(dtype) for r in rendered]
    depths = [r[1][None].to(dtype) for r in rendered]
    rel = [(pose_inverse(a) @ b).to(dtype) for a, b in zip(poses, poses[1:])]
    return images, depths, K.to(dtype), rel


def _starts(T_gt: torch.Tensor) -> torch.Tensor:
    """``(2, 4, 4)`` starts near ``T_gt``, in its dtype: entries that ``exp(log(T))`` would round."""
    return (pose_exp(NOISE) @ T_gt.double()).to(T_gt.dtype)


def test_zero_iterations_return_the_callers_matrices_exactly():
    """With no iteration the start is the best iterate: every row falls back, the loss is the initial
    loss, and T is the caller's matrix itself, not ``pose_exp(pose_log(T))``."""
    (ip, ic), (dp, dc), K, (T_gt,) = _frames(torch.float32)
    T0 = _starts(T_gt)
    res = refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(iterations=0, backend="autograd"))
    assert not torch.equal(pose_exp(res.xi), T0)  # the round trip would have changed it
    assert torch.equal(res.T, T0) and res.fell_back.all()
    assert torch.equal(res.loss, res.loss_initial) and res.loss_history.shape == (1, 2)


def test_a_row_that_falls_back_keeps_the_callers_matrix_and_a_moved_row_is_its_iterate():
    """Per row: where no pixel is valid (row 1's depth is 0) the row falls back to its start
    exactly; the other row moves and its T is ``pose_exp`` of its returned ``xi``."""
    (ip, ic), (dp, dc), K, (T_gt,) = _frames(torch.float64)
    T0 = _starts(T_gt)
    dp2, dc2 = torch.cat([dp, torch.zeros_like(dp)]), torch.cat([dc, torch.zeros_like(dc)])
    res = refine_pair(ip, ic, dp2, dc2, K, T0, FAST)
    assert res.fell_back.tolist() == [False, True]
    assert torch.equal(res.T[0], pose_exp(res.xi[0])) and not torch.equal(res.T[0], T0[0])
    assert torch.equal(res.T[1], T0[1])


def test_batch_one_images_broadcast_against_the_starts():
    """Images and depths of batch 1 against B starts give the same result as the images repeated B
    times, and ``K (3, 3)`` the same as ``K`` repeated per row: one problem per start."""
    (ip, ic), (dp, dc), K, (T_gt,) = _frames(torch.float64)
    T0 = _starts(T_gt)
    shared = refine_pair(ip, ic, dp, dc, K, T0, FAST)
    rep = lambda x: x.expand(2, *x.shape[1:]).clone()  # noqa: E731
    repeated = refine_pair(rep(ip), rep(ic), rep(dp), rep(dc), rep(K[None]), T0, FAST)
    assert torch.equal(shared.T, repeated.T) and torch.equal(shared.loss_history, repeated.loss_history)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_the_result_is_in_the_inputs_dtype_with_one_row_per_problem(dtype):
    """CorrectionResult: ``T (B, 4, 4)``, ``xi (B, 6)``, ``loss``/``loss_initial``/``fell_back``/
    ``best_iteration (B,)``, histories with N + 1 rows, all in the inputs' dtype (flags bool)."""
    (ip, ic), (dp, dc), K, (T_gt,) = _frames(dtype)
    res = refine_pair(ip, ic, dp, dc, K, _starts(T_gt), FAST)
    assert isinstance(res, CorrectionResult)
    assert res.T.shape == (2, 4, 4) and res.xi.shape == (2, 6) and res.loss.shape == res.loss_initial.shape == (2,)
    assert res.loss_history.shape == (6, 2) and res.xi_history.shape == (6, 2, 6) and res.best_iteration.shape == (2,)
    assert {t.dtype for t in (res.T, res.xi, res.loss, res.loss_initial, res.loss_history, res.xi_history)} == {dtype}
    assert res.fell_back.dtype == res.nonfinite.dtype == torch.bool


def test_doc_plus_with_alpha_one_is_doc_on_the_last_pair():
    """``alpha = 1`` gives the frame ``i-2`` no weight: the current pose is DOC's on the last pair and
    the previous pose is returned as given."""
    (i0, i1, i2), (d0, d1, d2), K, (T10, T21) = _frames(torch.float64, 3)
    T0 = _starts(T21)
    cfg = DOCConfig(iterations=5, backend="autograd", alpha=1.0)
    plus = refine_triplet(i0, i1, i2, d0, d1, d2, K, T10[None].expand(2, 4, 4), T0, cfg)
    pair = refine_pair(i1, i2, d1, d2, K, T0, cfg)
    assert isinstance(plus, TripletResult)
    assert torch.allclose(plus.T_cur, pair.T, atol=1e-12)
    assert torch.allclose(plus.T_prev, T10[None].expand(2, 4, 4), atol=1e-12)


def test_an_explainability_mask_of_ones_changes_nothing():
    """Explainability weights pixels; weight 1 everywhere is the energy without a mask."""
    (ip, ic), (dp, dc), K, (T_gt,) = _frames(torch.float64)
    T0 = _starts(T_gt)
    plain = refine_pair(ip, ic, dp, dc, K, T0, FAST)
    ones = torch.ones_like(dp)
    masked = refine_pair(ip, ic, dp, dc, K, T0, FAST, explain_prev=ones, explain_cur=ones)
    assert torch.allclose(masked.T, plain.T, atol=1e-12) and torch.allclose(masked.loss_history, plain.loss_history, rtol=1e-12)


@pytest.mark.parametrize("config", [{"iterations": 5}, None, "doc"])
def test_a_config_that_is_not_a_docconfig_is_a_type_error_naming_it(config):
    """``config`` must be a DOCConfig (a dict or None is not converted)."""
    (ip, ic), (dp, dc), K, (T_gt,) = _frames(torch.float32)
    with pytest.raises(TypeError, match="config: expected a DOCConfig"):
        refine_pair(ip, ic, dp, dc, K, T_gt[None], config)  # type: ignore[arg-type]
