"""Coarse-to-fine optimisation (docvo.correction.coarse_to_fine, through refine_pair/refine_triplet
with ``pyramid_levels``): one level is the single-level optimisation, a pyramid is never worse at full
resolution, and it keeps the batch and fall-back contracts."""

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.config import OPTIMIZERS, DOCConfig
from docvo.correction.energy import doc_energy, prepare_frame
from docvo.correction.problem import pair_problem, triplet_problem
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_log


def _same_result(a, b):
    for name in ("T", "xi", "loss", "loss_initial", "loss_history", "xi_history", "best_iteration", "fell_back", "nonfinite"):
        assert torch.equal(getattr(a, name), getattr(b, name)), name


@given(st.integers(0, 1000), st.floats(0.0, 4.0), st.integers(1, 3), st.sampled_from(OPTIMIZERS), st.integers(0, 6))
def test_one_level_is_the_single_level_optimisation(scenes, seed, rot_deg, B, optimizer, iterations):
    """``pyramid_levels=1`` (with or without explicit per-level iterations) gives bit-identical
    results to the plain configuration, for every optimiser."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, B, rot_deg, 0.05, seed)
    base = DOCConfig(optimizer=optimizer, iterations=iterations)
    plain = refine_pair(ip, ic, dp, dc, K, T0, base)
    assert plain.level_loss_history == () and plain.loss_history.shape[0] == iterations + 1
    _same_result(plain, refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(optimizer=optimizer, iterations=99, pyramid_iterations=(iterations,))))
    _same_result(plain, refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(optimizer=optimizer, iterations=iterations, pyramid_levels=1)))


#: Image size at which three levels (coarsest 8 x 24) fit.
H32, W32 = 32, 96


@given(
    st.floats(0.0, 8.0),
    st.floats(0.0, 0.3),
    st.integers(1, 3),
    st.integers(0, 1000),
    st.sampled_from(OPTIMIZERS),
    st.sampled_from([2, 3]),
    st.sampled_from(["l1_truncated", "l1"]),
)
def test_pyramid_never_worse_at_full_resolution(scenes, rot_deg, trans_m, B, seed, optimizer, levels, loss):
    """For any start, optimiser and level count, the returned pose is finite, its energy recomputed
    on the full-resolution frames is <= the start's full-resolution energy, and it is the best row
    of the returned (full-resolution) history."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float32, H32, W32)
    T0 = scenes.perturbed(T_gt, B, rot_deg, trans_m, seed)
    cfg = DOCConfig(optimizer=optimizer, pyramid_levels=levels, pyramid_iterations=(3,) * (levels - 1) + (2,), loss=loss, backend="autograd")
    res = refine_pair(ip, ic, dp, dc, K, T0, cfg)
    assert torch.isfinite(res.T).all() and torch.isfinite(res.xi).all()
    Kb = K.expand(B, 3, 3)
    prev = prepare_frame(ip.expand(B, -1, -1, -1), dp.expand(B, -1, -1, -1), Kb)
    cur = prepare_frame(ic.expand(B, -1, -1, -1), dc.expand(B, -1, -1, -1), Kb)
    start = doc_energy(pair_problem(), pose_log(T0), [prev, cur], Kb, cfg.terms)
    final = doc_energy(pair_problem(), res.xi, [prev, cur], Kb, cfg.terms)
    assert torch.allclose(res.loss_initial, start, rtol=1e-6)
    assert (final <= start + 1e-7).all()
    assert torch.allclose(final, res.loss, rtol=1e-5, atol=1e-7)
    assert res.loss_history.shape == (2 + 2, B) and len(res.level_loss_history) == levels - 1
    assert torch.equal(res.loss, res.loss_history.min(0).values)
    assert torch.equal(res.fell_back, res.best_iteration == 0)


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_pyramid_triplet_never_worse(scenes, optimizer):
    """DOC+ with two levels: finite poses, full-resolution energy <= the start's."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float32, H32, W32)
    T10 = pose_exp(scenes.xi_gt.float() * 0.5)[None].expand(3, 4, 4)
    T0 = scenes.perturbed(T_gt, 3, 2.0, 0.05, 7)
    cfg = DOCConfig(optimizer=optimizer, pyramid_levels=2, pyramid_iterations=(4, 2), backend="autograd")
    res = refine_triplet(ip, ip, ic, dp, dp, dc, K, T10, T0, cfg)
    assert torch.isfinite(res.T_prev).all() and torch.isfinite(res.T_cur).all()
    Kb = K.expand(3, 3, 3)
    fr = [prepare_frame(i.expand(3, -1, -1, -1), d.expand(3, -1, -1, -1), Kb) for i, d in ((ip, dp), (ip, dp), (ic, dc))]
    triplet = triplet_problem(cfg.alpha, cfg.prev_lr_scale)
    start = doc_energy(triplet, torch.cat([pose_log(T10), pose_log(T0)], -1), fr, Kb, cfg.terms)
    final = doc_energy(triplet, torch.cat([res.xi_prev, res.xi_cur], -1), fr, Kb, cfg.terms)
    assert (final <= start + 1e-7).all()


def test_pyramid_all_invalid_falls_back(scenes):
    """No valid depth at any level: every level is flat, the initial pose comes back flagged."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float32, H32, W32)
    T0 = scenes.perturbed(T_gt, 2, 1.0, 0.05, 4)
    for optimizer in OPTIMIZERS:
        cfg = DOCConfig(optimizer=optimizer, pyramid_levels=3, iterations=3)
        res = refine_pair(ip, ic, torch.zeros_like(dp), torch.zeros_like(dc), K, T0, cfg)
        assert res.fell_back.all() and torch.equal(res.T, T0) and not res.nonfinite.any()


def test_pyramid_batch_is_independent_problems(scenes):
    """A batch with a pyramid gives the same poses as separate calls (float64)."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float64, H32, W32)
    T0 = scenes.perturbed(T_gt, 3, 2.0, 0.05, 1)
    for optimizer in ("adam", "levenberg-marquardt"):
        cfg = DOCConfig(optimizer=optimizer, pyramid_levels=3, iterations=4)
        batched = refine_pair(ip, ic, dp, dc, K, T0, cfg)
        for b in range(3):
            single = refine_pair(ip, ic, dp, dc, K, T0[b : b + 1], cfg)
            assert torch.allclose(single.T[0], batched.T[b], atol=1e-9)
