"""Gauss-Newton / Levenberg-Marquardt correction: exact Jacobians, never worse, converging, monotone."""

import pytest
import torch
from hypothesis import assume, given
from hypothesis import strategies as st

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import doc_energy, prepare_frame, warp_term
from docvo.correction.gauss_newton import IRLS_EPS, linearise_warp, normal_equations, normal_equations_A, warps_jacobian
from docvo.correction.problem import pair_problem, triplet_problem
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_inverse, relative_pose_error
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes
from docvo.testing import strategies as sd

SECOND_ORDER = ["gauss-newton", "levenberg-marquardt"]


@given(
    sd.intrinsics(12, 16),
    sd.depth_maps(12, 16, min_depth=3.0, max_depth=10.0),
    sd.depth_maps(12, 16, min_depth=3.0, max_depth=10.0),
    sd.images(12, 16),
    sd.images(12, 16),
    sd.small_pose_vectors(0.02, 0.1),
    st.integers(0, 1),
)
def test_analytic_jacobian_matches_autograd(off_kink_pixels, at_most_pixels, K, depth_a, depth_b, image_a, image_b, xi, direction):
    """d(residuals)/d(r, t) from the bilinear-patch / projection chain equals autograd (float64), for
    the forward (``T``) and the backward (``inv(T)``) warp of DOC, samples kept off integer kinks (at
    most 48 of them, spread over the image)."""
    Kb = K[None]
    prev, cur = prepare_frame(image_a[None], depth_a[None], Kb), prepare_frame(image_b[None], depth_b[None], Kb)
    src, tgt = (prev, cur) if direction == 0 else (cur, prev)
    xi = xi[None]
    T = pair_problem().warp_transforms(xi)[direction]
    keep = at_most_pixels(off_kink_pixels(tgt.depth, K, T)[0].flatten())
    assume(keep.sum() >= 10)
    terms = EnergyTerms(loss="l1")

    def residuals(x):
        w = warp_term(src, tgt, pair_problem().warp_transforms(x)[direction], Kb, terms).warped - tgt.image
        return w.flatten(2)[0][:, keep]  # (C, M)

    expected = torch.autograd.functional.jacobian(residuals, xi)[:, :, 0]  # (C, M, 6)
    J_A = linearise_warp(src, tgt, T, Kb, terms).jacobian()
    D = warps_jacobian(pair_problem(), xi)[:, direction]  # (1, 12, 6)
    analytic = (J_A @ D[:, None])[0][:, keep]
    assert torch.allclose(analytic, expected, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("robust_eps", [IRLS_EPS, 0.02])
def test_factorised_normal_equations_match_residual_jacobian(scenes, robust_eps):
    """``H, g`` formed from the per-pixel factors equal ``sum omega J J^T`` and ``sum omega e J``."""
    (f1, f2), K, _ = _frames64(2, scenes.xi_gt)
    terms = EnergyTerms()
    T = pose_exp(scenes.xi_gt[None] + 0.01)
    lin = linearise_warp(f1, f2, T, K, terms)
    J = lin.jacobian()
    C = lin.e.shape[1]
    omega = lin.w[:, None] / (C * lin.n[:, None, None] * lin.e.abs().clamp_min(robust_eps))
    H, g = normal_equations_A(f1, f2, T, K, terms, robust_eps)
    assert torch.allclose(H, torch.einsum("bcni,bcn,bcnj->bij", J, omega, J), rtol=1e-10)
    assert torch.allclose(g, torch.einsum("bcni,bcn->bi", J, omega * lin.e), rtol=1e-10, atol=1e-14)


def _frames64(n, xi_gt):
    K = default_intrinsics(24, 64)
    planes = two_planes(seed=4, near=2.0, far=5.0)
    poses = [pose_exp(xi_gt * i) for i in range(n)]
    frames = []
    for T in poses:
        img, dep, _ = render_planes(planes, T, K, 24, 64)
        frames.append(prepare_frame(img[None], dep[None], K[None]))
    return frames, K[None], poses


@pytest.mark.parametrize("loss", ["l1", "l1_truncated"])
def test_irls_gradient_is_the_energy_gradient(scenes, loss):
    """With a vanishing IRLS floor, ``g`` of the normal equations is autograd's gradient of the DOC
    and DOC+ energies (so the chain through inverse and composition is exact too)."""
    (f0, f1, f2), K, poses = _frames64(3, scenes.xi_gt)
    terms = EnergyTerms(loss=loss)
    g0 = torch.Generator().manual_seed(0)
    xi = scenes.xi_gt[None] + 0.01 * torch.randn(1, 6, generator=g0, dtype=torch.float64)
    _, g = normal_equations(xi, pair_problem(), [f1, f2], K, terms, eps=1e-12)
    x = xi.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(doc_energy(pair_problem(), x, [f1, f2], K, terms).sum(), x)
    assert torch.allclose(g, grad, rtol=1e-6, atol=1e-10)

    x12 = torch.cat([scenes.xi_gt[None], xi], -1)
    triplet = triplet_problem(0.8, 0.1)
    _, g = normal_equations(x12, triplet, [f0, f1, f2], K, terms, eps=1e-12)
    x = x12.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(doc_energy(triplet, x, [f0, f1, f2], K, terms).sum(), x)
    assert torch.allclose(g, grad, rtol=1e-6, atol=1e-10)


@given(
    st.floats(0.0, 5.0),
    st.floats(0.0, 0.3),
    st.integers(1, 4),
    st.integers(0, 1000),
    st.sampled_from(SECOND_ORDER),
    st.sampled_from(["truncation", "huber"]),
    st.sampled_from(["l1_truncated", "l1"]),
)
def test_second_order_never_above_initial(scenes, rot_deg, trans_m, B, seed, optimizer, robust, loss):
    """GN and LM return a finite pose whose DOC energy is <= the start's, for any perturbation."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, B, rot_deg, trans_m, seed)
    cfg = DOCConfig(optimizer=optimizer, iterations=4, robust=robust, loss=loss)
    res = refine_pair(ip, ic, dp, dc, K, T0, cfg)
    assert torch.isfinite(res.T).all() and torch.isfinite(res.loss).all()
    assert (res.loss <= res.loss_initial).all()
    assert res.loss_history.shape == (5, B) and res.xi_history.shape == (5, B, 6)
    assert torch.equal(res.loss, res.loss_history.min(0).values)


@pytest.mark.parametrize("optimizer", SECOND_ORDER)
def test_second_order_halves_rotation_error(scenes, optimizer):
    """Two-planes scene, 1 deg + 5 cm, 10 iterations: rotation error more than halved in >= 90% of
    16 trials."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, 16, 1.0, 0.05, 2)
    res = refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(optimizer=optimizer, iterations=10))
    r0, _ = relative_pose_error(T0, T_gt)
    r1, _ = relative_pose_error(res.T, T_gt)
    assert (r1 < 0.5 * r0).float().mean() >= 0.9


@given(st.integers(0, 1000), st.floats(0.5, 4.0), st.sampled_from([1e-6, 1e-3, 1.0, 100.0]))
def test_lm_energy_is_monotone(scenes, seed, rot_deg, lambda0):
    """LM's history holds only accepted iterates: its energy never increases."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, 3, rot_deg, 0.05, seed)
    res = refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(optimizer="levenberg-marquardt", iterations=6, lm_lambda0=lambda0))
    assert (res.loss_history[1:] <= res.loss_history[:-1]).all()


def test_second_order_batch_is_independent_problems(scenes):
    """A batch of B problems gives the same poses as B separate calls (float64)."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float64)
    T0 = scenes.perturbed(T_gt, 3, 1.0, 0.05, 0)
    cfg = DOCConfig(optimizer="levenberg-marquardt", iterations=5)
    batched = refine_pair(ip, ic, dp, dc, K, T0, cfg)
    for b in range(3):
        single = refine_pair(ip, ic, dp, dc, K, T0[b : b + 1], cfg)
        assert torch.allclose(single.T[0], batched.T[b], atol=1e-9)


@pytest.mark.parametrize("optimizer", SECOND_ORDER)
def test_second_order_triplet_moves_previous_less(scenes, optimizer):
    """DOC+ with GN/LM corrects the current pose; the more damped previous pose moves much less."""
    frames, K, poses = _frames64(3, scenes.xi_gt)
    img = [f.image.float() for f in frames]
    dep = [f.depth.float() for f in frames]
    T10 = (pose_inverse(poses[0]) @ poses[1]).float()[None].expand(6, 4, 4)
    T21_gt = (pose_inverse(poses[1]) @ poses[2]).float()
    T21 = scenes.perturbed(T21_gt, 6, 1.0, 0.05, 3)
    res = refine_triplet(*img, *dep, K[0].float(), T10, T21, DOCConfig(optimizer=optimizer, iterations=10))
    r0, _ = relative_pose_error(T21, T21_gt)
    r1, _ = relative_pose_error(res.T_cur, T21_gt)
    assert r1.median() < 0.5 * r0.median()
    assert relative_pose_error(res.T_prev, T10)[0].median() < 0.5 * relative_pose_error(res.T_cur, T21)[0].median()


def test_all_invalid_pixels_fall_back(scenes):
    """No valid pixel: flat energy, zero normal equations, the initial pose is returned as fallback."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    T0 = scenes.perturbed(T_gt, 2, 1.0, 0.05, 4)
    for optimizer in SECOND_ORDER:
        res = refine_pair(ip, ic, torch.zeros_like(dp), torch.zeros_like(dc), K, T0, DOCConfig(optimizer=optimizer))
        assert res.fell_back.all() and torch.equal(res.T, T0) and not res.nonfinite.any()


@pytest.mark.parametrize(
    "field,value",
    [("optimizer", "sgd"), ("lm_lambda0", -1.0), ("lm_up", 1.0), ("lm_down", 1.0), ("robust", "cauchy"), ("huber_delta", 0.0)],
)
def test_bad_second_order_config_is_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        DOCConfig(**{field: value})


def test_ssim_is_not_supported_by_second_order():
    with pytest.raises(ValueError, match="not supported by optimizer 'gauss-newton'"):
        DOCConfig(optimizer="gauss-newton", loss="ssim")


@given(st.integers(0, 1000), st.sampled_from([IRLS_EPS, 0.02]), st.integers(1, 3), st.sampled_from(["l1_truncated", "l1"]),
       st.booleans(), st.booleans())
def test_fused_normal_equations_equal_eager_float64(scenes, seed, robust_eps, B, loss, triplet, explain):
    """The fused normal equations (FusedObjective.normal_equations: per warp one kernel pass for the
    warp, masks, truncation threshold, IRLS weights, Jacobian in a left increment and its sums, then
    the pose chain) equal the eager ones (normal_equations: warp_term, per-pixel factors in A,
    autograd chain) in float64 to 1e-9 relative to the largest entry, for DOC and DOC+, any pose,
    with or without explainability, and frames shared by the batch or distinct per problem."""
    from docvo.correction.fused.bridge import FusedObjective

    (f0, f1, f2), K, _ = _frames64(3, scenes.xi_gt)
    g0 = torch.Generator().manual_seed(seed)
    problem = triplet_problem(0.8, 0.1) if triplet else pair_problem()
    x = torch.cat([scenes.xi_gt[None]] * (2 if triplet else 1), 1) + 0.02 * torch.randn(B, 12 if triplet else 6, generator=g0,
                                                                                        dtype=torch.float64)
    frames = (f0, f1, f2) if triplet else (f1, f2)
    if seed % 2:  # shared (broadcast) frames
        fb = [prepare_frame(f.image.expand(B, -1, -1, -1), f.depth.expand(B, -1, -1, -1), K.expand(B, 3, 3),
                            torch.rand(1, 1, 24, 64, generator=g0, dtype=torch.float64).expand(B, -1, -1, -1) if explain else None)
              for f in frames]
    else:  # a different brightness and explainability per problem
        gain = torch.linspace(0.8, 1.0, B, dtype=torch.float64)[:, None, None, None]
        fb = [prepare_frame(f.image * gain, f.depth.expand(B, -1, -1, -1).clone(), K.expand(B, 3, 3),
                            torch.rand(B, 1, 24, 64, generator=g0, dtype=torch.float64) if explain else None) for f in frames]
    terms = EnergyTerms(loss=loss)
    H_e, g_e = normal_equations(x, problem, fb, K.expand(B, 3, 3), terms, robust_eps)
    H_f, g_f = FusedObjective(problem, fb, K.expand(B, 3, 3), terms).normal_equations(x, robust_eps)
    assert H_f.dtype == torch.float64 and torch.allclose(H_f, H_f.transpose(1, 2), rtol=0, atol=1e-12 * H_f.abs().max())
    assert (H_f - H_e).abs().max() <= 1e-9 * H_e.abs().max()
    assert (g_f - g_e).abs().max() <= 1e-9 * g_e.abs().max().clamp_min(1e-300)


def test_second_order_fused_and_eager_assembly_agree(scenes):
    """GN with the fused normal equations (backend auto) and with the eager ones (backend autograd)
    reach the same poses on the float64 scene (the energies differ only by round-off between backends)."""
    ip, ic, dp, dc, K, T_gt = scenes.pair(torch.float64)
    T0 = scenes.perturbed(T_gt, 3, 1.0, 0.05, 5)
    a = refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(optimizer="gauss-newton", iterations=5))
    b = refine_pair(ip, ic, dp, dc, K, T0, DOCConfig(optimizer="gauss-newton", iterations=5, backend="autograd"))
    assert torch.allclose(a.T, b.T, atol=1e-8)


@given(sd.pose_vectors(), sd.pose_vectors(), st.booleans())
def test_closed_form_chain_jacobian_equals_autograds(xi_a, xi_b, triplet):
    """The left-increment Jacobian of every warp's ``T_src_tgt`` in closed form
    (chain_left_jacobians) equals the one derived from autograd's ``dA/dx`` (left_increment_jacobian
    of warps_jacobian) in float64, for DOC and DOC+, at any pose (rotation angles near 0 and near pi
    included)."""
    from docvo.correction.fused.bridge import chain_left_jacobians, left_increment_jacobian

    problem = triplet_problem(0.8, 0.1) if triplet else pair_problem()
    x = torch.cat([xi_a, xi_b])[None] if triplet else xi_a[None]
    T = torch.stack(problem.warp_transforms(x), dim=1)
    expected = left_increment_jacobian(T, warps_jacobian(problem, x))
    got = torch.from_numpy(chain_left_jacobians(problem, x.numpy()))
    assert torch.allclose(got, expected, rtol=1e-7, atol=1e-9 * (1 + expected.abs().max()))
