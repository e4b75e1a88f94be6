"""The DOC energy: exact gradients (float64 gradcheck) and its minimum at the true pose."""

import torch
from hypothesis import assume, given
from hypothesis import strategies as st

from docvo.correction.config import EnergyTerms
from docvo.correction.energy import doc_energy, prepare_frame, warp_term
from docvo.correction.problem import pair_problem, triplet_problem
from docvo.geometry.se3 import pose_exp, pose_inverse, pose_log
from docvo.geometry.warp import project_to_source
from docvo.synthetic.planes import Plane, Texture, default_intrinsics, render_planes, two_planes
from docvo.testing import strategies as sd


def _pair(H, W, xi_gt, planes):
    K = default_intrinsics(H, W)
    T_w_cur = pose_exp(xi_gt)
    ip, dp, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
    ic, dc, _ = render_planes(planes, T_w_cur, K, H, W)
    prev = prepare_frame(ip[None], dp[None], K[None])
    cur = prepare_frame(ic[None], dc[None], K[None])
    return prev, cur, K[None], T_w_cur


def _masks_constant_near(xi, prev, cur, K, terms, eps):
    """True when no mask (validity, occlusion, truncation) and no bilinear cell changes within +-eps
    of xi: there the energy is smooth and finite differences are meaningful."""
    def state(x):
        T = pose_exp(x)[None]
        out = []
        for src, tgt, TT in ((prev, cur, T), (cur, prev, pose_inverse(T))):
            w = warp_term(src, tgt, TT, K, terms)
            uv, _, _ = project_to_source(tgt.points, TT, K)
            out += [w.weight, w.valid, uv.floor()]
        return out

    ref = state(xi)
    for k in range(6):
        for s in (-1, 1):
            x = xi.clone()
            x[k] += s * eps * 10
            if not all(torch.equal(a, b) for a, b in zip(ref, state(x))):
                return False
    return True


@given(sd.small_pose_vectors(0.02, 0.1), st.sampled_from(["l1_truncated", "l1", "ssim"]), st.booleans())
def test_gradcheck_doc_energy(delta, loss, occlusion):
    """gradcheck of the full DOC energy (forward + backward, masks, truncation) w.r.t. (r, t)."""
    H, W = 10, 14
    xi_gt = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.4], dtype=torch.float64)
    prev, cur, K, _ = _pair(H, W, xi_gt, two_planes(seed=1, near=2.0, far=4.0))
    terms = EnergyTerms(loss=loss, occlusion=occlusion)
    xi = pose_log(pose_exp(xi_gt) @ pose_exp(delta))
    assume(_masks_constant_near(xi, prev, cur, K, terms, 1e-7))

    def f(x):
        return doc_energy(pair_problem(), x[None], [prev, cur], K, terms)

    assert torch.autograd.gradcheck(f, (xi.clone().requires_grad_(True),), eps=1e-7, atol=1e-6)


def test_gradcheck_doc_plus_energy():
    """gradcheck of the DOC+ energy w.r.t. both pose vectors at a fixed off-kink configuration."""
    H, W = 10, 14
    K = default_intrinsics(H, W)
    planes = two_planes(seed=2, near=2.0, far=4.0)
    poses = [pose_exp(torch.tensor([0.0, 0.01 * i, 0.0, 0.03 * i, 0.0, 0.3 * i], dtype=torch.float64)) for i in range(3)]
    frames = []
    for T in poses:
        img, d, _ = render_planes(planes, T, K, H, W)
        frames.append(prepare_frame(img[None], d[None], K[None]))
    terms = EnergyTerms(loss="l1")
    xp = pose_log(pose_inverse(poses[0]) @ poses[1]) + 0.003
    xc = pose_log(pose_inverse(poses[1]) @ poses[2]) - 0.002

    def f(a, b):
        return doc_energy(triplet_problem(0.8, 0.1), torch.cat([a, b])[None], frames, K[None], terms)

    assert torch.autograd.gradcheck(f, (xp.clone().requires_grad_(True), xc.clone().requires_grad_(True)), eps=1e-7, atol=1e-6)


def _smooth_plane():
    # Long wavelengths keep the bilinear interpolation error (the energy's floor at the true pose) tiny.
    return [Plane(normal=(0.1, -0.1, 1.0), offset=4.0, texture=Texture.random(5, min_wavelength=0.6, max_wavelength=3.0))]


@given(st.sampled_from([0.002, 0.005]), st.sampled_from(["l1_truncated", "l1", "ssim"]))
def test_energy_is_minimal_at_the_true_pose(h, loss):
    """At the exact pose with exact depth the energy is at its minimum: moving any coordinate either
    way raises it, and its symmetric (central-difference) derivative is near zero compared with the
    one-sided slopes.  (L1 has a kink at the minimum, so the autograd gradient there is a subgradient
    of the per-pixel interpolation residuals, not 0; the central difference is the right measure.)"""
    H, W = 48, 64
    xi_gt = torch.tensor([0.0, 0.03, 0.0, 0.1, 0.0, 0.5], dtype=torch.float64)
    prev, cur, K, T_gt = _pair(H, W, xi_gt, _smooth_plane())
    terms = EnergyTerms(loss=loss)

    def E(d):
        return doc_energy(pair_problem(), pose_log(T_gt @ pose_exp(d))[None], [prev, cur], K, terms).item()

    e0 = E(torch.zeros(6, dtype=torch.float64))
    for k in range(6):
        d = torch.zeros(6, dtype=torch.float64)
        d[k] = h
        e_plus, e_minus = E(d), E(-d)
        assert e_plus > e0 and e_minus > e0, (k, e0, e_plus, e_minus)
        slope = 0.5 * (e_plus + e_minus - 2 * e0) / h
        central = abs(e_plus - e_minus) / (2 * h)
        assert central < 0.25 * slope, (k, central, slope)
