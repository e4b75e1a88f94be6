"""The fused kernels (docvo.correction.fused) give the autograd reference's energy and gradient, by
both of the bridge's routes (torch pose chain: value; numpy pose chain: value_and_grad), and the
same refined poses; the backend switch of DOCConfig picks and refuses them as documented."""

import math

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import doc_energy, prepare_frame, warp_term
from docvo.correction.fused.bridge import FusedObjective
from docvo.correction.fused.kernels import NUMBA_AVAILABLE
from docvo.correction.fused.warp_losses import fused_valid_counts
from docvo.correction.problem import pair_problem, triplet_problem
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_inverse, pose_log
from docvo.geometry.warp import project_to_source
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes
from docvo.testing import strategies as sd

pytestmark = pytest.mark.skipif(not NUMBA_AVAILABLE, reason="numba not installed")

H, W = 14, 22
XI_STEP = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.3], dtype=torch.float64)


def _frames(seed: int, B: int, explain: bool, channels: int = 3, dtype=torch.float64):
    """Three consecutive views of two planes, each frame broadcast (or not) to batch ``B``."""
    K = default_intrinsics(H, W)
    planes = two_planes(seed=seed, near=2.0, far=4.5)
    g = torch.Generator().manual_seed(seed)
    frames, poses = [], [pose_exp(XI_STEP * i) for i in range(3)]
    for T in poses:
        img, d, _ = render_planes(planes, T, K, H, W)
        img = img[:channels][None].to(dtype).expand(B, -1, -1, -1)
        d = d[None].to(dtype)
        if B > 1:  # a real batch: per-element depth changes, so no frame is shared
            d = d * (1 + 0.01 * torch.arange(B, dtype=dtype))[:, None, None, None]
        m = torch.rand(1, 1, H, W, generator=g, dtype=dtype).expand(B, -1, -1, -1) if explain else None
        frames.append(prepare_frame(img, d.expand(B, -1, -1, -1), K.to(dtype).expand(B, 3, 3), m))
    return frames, K.to(dtype).expand(B, 3, 3), poses


terms_strategy = st.builds(
    EnergyTerms,
    loss=st.sampled_from(["l1", "l1_truncated"]),
    occlusion=st.booleans(),
    occlusion_form=st.sampled_from(["printed", "compensated"]),
    explainability=st.booleans(),
    d_max=st.sampled_from([3.0, 5.0]),
)


def _energy_and_grad(f, x):
    """Autograd reference: ``f(x) (B,)`` and its gradient ``(B, P)``."""
    x = x.detach().clone().requires_grad_(True)
    e = f(x)
    (g,) = torch.autograd.grad(e.sum(), x)
    return e.detach(), g


def _assert_fused_equals_reference(problem, frames, K, terms, x, rtol=1e-9):
    """Both fused routes give the autograd energy at ``x``; the numpy route also its gradient."""
    e_ref, g_ref = _energy_and_grad(lambda y: doc_energy(problem, y, frames, K, terms), x)
    objective = FusedObjective(problem, frames, K, terms)
    _assert_close(objective.value(x), e_ref, rtol)
    e, g = objective.value_and_grad(x.detach().numpy())
    _assert_close(torch.from_numpy(e), e_ref, rtol)
    _assert_close(torch.from_numpy(g), g_ref, rtol)


def _assert_close(a, b, rtol=1e-9):
    scale = b.abs().max().clamp_min(1e-300)
    assert ((a - b).abs() <= rtol * scale).all(), ((a - b).abs().max() / scale).item()


@given(sd.small_pose_vectors(0.05, 0.2), terms_strategy, st.booleans(), st.integers(0, 50), st.sampled_from([1, 3]))
def test_fused_pair_energy_and_gradient_equal_autograd(delta, terms, explain, seed, B):
    """DOC energy and d(energy)/d(r, t), float64: fused == autograd to 1e-9 (relative to the largest entry)."""
    (_, prev, cur), K, poses = _frames(seed, B, explain)
    xi = pose_log(pose_inverse(poses[1]) @ poses[2] @ pose_exp(delta)).expand(B, 6).clone()
    xi = xi + 0.002 * torch.arange(B, dtype=xi.dtype)[:, None]
    _assert_fused_equals_reference(pair_problem(), [prev, cur], K, terms, xi)


@given(sd.small_pose_vectors(0.03, 0.1), sd.small_pose_vectors(0.03, 0.1), terms_strategy, st.booleans(), st.integers(0, 50))
def test_fused_triplet_energy_and_gradient_equal_autograd(d_prev, d_cur, terms, explain, seed):
    """DOC+ energy and its gradient w.r.t. both pose vectors (through the inverse and the composition
    T_20 = T_10 T_21), float64: fused == autograd."""
    (f0, f1, f2), K, poses = _frames(seed, 2, explain)
    xp = pose_log(pose_inverse(poses[0]) @ poses[1] @ pose_exp(d_prev)).expand(2, 6)
    xc = pose_log(pose_inverse(poses[1]) @ poses[2] @ pose_exp(d_cur)).expand(2, 6)
    _assert_fused_equals_reference(triplet_problem(0.7, 0.1), [f0, f1, f2], K, terms, torch.cat([xp, xc], -1))


@pytest.mark.parametrize("channels", [1, 2])
def test_fewer_channels(channels):
    """Grey and two-channel images (zero-filled channels in the kernels): fused == autograd."""
    (_, prev, cur), K, poses = _frames(3, 1, True, channels)
    xi = pose_log(pose_inverse(poses[1]) @ poses[2])[None] + 0.003
    _assert_fused_equals_reference(pair_problem(), [prev, cur], K, EnergyTerms(), xi)


def test_identity_pose_energy():
    """At the identity pose every sample sits on integer pixel coordinates (the energy's kinks): the
    energy is the same; the gradient is then a one-sided derivative either path may pick, so only
    its finiteness is checked."""
    (_, prev, cur), K, _ = _frames(3, 1, True)
    terms = EnergyTerms()
    xi = torch.zeros(1, 6, dtype=torch.float64)
    e_ref, _ = _energy_and_grad(lambda x: doc_energy(pair_problem(), x, [prev, cur], K, terms), xi)
    objective = FusedObjective(pair_problem(), [prev, cur], K, terms)
    e, g = objective.value_and_grad(xi.numpy())
    _assert_close(objective.value(xi), e_ref)
    _assert_close(torch.from_numpy(e), e_ref)
    assert np.isfinite(g).all()


def _scene32(Hs=24, Ws=64):
    K = default_intrinsics(Hs, Ws)
    planes = two_planes(seed=4, near=2.0, far=5.0)
    poses = [pose_exp(XI_STEP * i) for i in range(3)]
    frames = [render_planes(planes, T, K, Hs, Ws) for T in poses]
    return [f[0][None].float() for f in frames], [f[1][None].float() for f in frames], K.float(), poses


def _perturbed(T, B, rot_deg, trans_m, seed):
    g = torch.Generator().manual_seed(seed)
    r = torch.randn(B, 3, generator=g, dtype=torch.float64)
    t = torch.randn(B, 3, generator=g, dtype=torch.float64)
    r = r / r.norm(dim=-1, keepdim=True) * math.radians(rot_deg)
    t = t / t.norm(dim=-1, keepdim=True) * trans_m
    return (T @ pose_exp(torch.cat([r, t], -1))).float()


@pytest.mark.parametrize("loss", ["l1_truncated", "l1"])
def test_refined_poses_agree_after_20_iterations(loss):
    """20 Adam iterations, DOC and DOC+: float64 fused == float64 autograd (every iterate's energy
    to 1e-10, poses to 1e-10); float32 fused vs float32 autograd: poses within 1e-4, and both
    float32 energy histories within 3e-3 of the float64 one (float32 round-off: the truncation's
    threshold moves pixels in and out, by 1e-3 for the autograd path itself)."""
    img, dep, K, poses = _scene32()
    T21_gt = pose_inverse(poses[1]) @ poses[2]
    T0 = pose_exp(pose_log(_perturbed(T21_gt, 4, 1.0, 0.05, 0).double()))  # rigid in float64 too
    T10 = (pose_inverse(poses[0]) @ poses[1])[None].expand(4, 4, 4)
    fused, ref = DOCConfig(loss=loss, backend="fused"), DOCConfig(loss=loss, backend="autograd")
    f64 = [x.double() for x in img], [x.double() for x in dep], K.double()
    a = refine_pair(f64[0][1], f64[0][2], f64[1][1], f64[1][2], f64[2], T0, fused)
    b = refine_pair(f64[0][1], f64[0][2], f64[1][1], f64[1][2], f64[2], T0, ref)
    assert (a.xi - b.xi).abs().max() < 1e-10
    _assert_close(a.loss_history, b.loss_history, rtol=1e-10)
    a3 = refine_triplet(*f64[0], *f64[1], f64[2], T10, T0, fused)
    b3 = refine_triplet(*f64[0], *f64[1], f64[2], T10, T0, ref)
    assert (a3.xi_cur - b3.xi_cur).abs().max() < 1e-10 and (a3.xi_prev - b3.xi_prev).abs().max() < 1e-10
    T0f, T10f = T0.float(), T10.float()
    af = refine_pair(img[1], img[2], dep[1], dep[2], K, T0f, fused)
    bf = refine_pair(img[1], img[2], dep[1], dep[2], K, T0f, ref)
    assert (af.xi - bf.xi).abs().max() < 1e-4
    for r in (af, bf):
        assert ((r.loss_history.double() - b.loss_history).abs() <= 3e-3 * b.loss_history).all()
    af = refine_triplet(*img, *dep, K, T10f, T0f, fused)
    bf = refine_triplet(*img, *dep, K, T10f, T0f, ref)
    assert (af.xi_cur - bf.xi_cur).abs().max() < 1e-4 and (af.xi_prev - bf.xi_prev).abs().max() < 1e-4


def test_backend_selection():
    """auto uses the fused path where it applies (same result as fused) and autograd for SSIM;
    fused refuses SSIM; an unknown backend is rejected."""
    img, dep, K, poses = _scene32(12, 32)
    T0 = _perturbed(pose_inverse(poses[1]) @ poses[2], 2, 1.0, 0.05, 1)
    args = (img[1], img[2], dep[1], dep[2], K, T0)
    auto = refine_pair(*args, DOCConfig(backend="auto", iterations=3))
    fused = refine_pair(*args, DOCConfig(backend="fused", iterations=3))
    assert torch.equal(auto.xi, fused.xi)
    ssim_auto = refine_pair(*args, DOCConfig(backend="auto", loss="ssim", iterations=3))
    ssim_ref = refine_pair(*args, DOCConfig(backend="autograd", loss="ssim", iterations=3))
    assert torch.equal(ssim_auto.xi, ssim_ref.xi)
    with pytest.raises(ValueError, match="ssim"):
        refine_pair(*args, DOCConfig(backend="fused", loss="ssim"))
    with pytest.raises(ValueError, match="backend"):
        DOCConfig(backend="gpu")


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_valid_counts_equal_tensor_path(dtype):
    """fused_valid_counts (the overlap check's kernel) counts the valid pixels of project_to_source,
    for poses that keep all, part and almost none of the view."""
    (_, _, cur), K, _ = _frames(3, 3, False, dtype=dtype)
    xi = torch.tensor([[0.0, 0.1, 0.0, 0.5, 0.0, 0.3], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.3, -0.2, 0.1, 2.0, 1.0, 0.0]], dtype=dtype)
    T = pose_exp(xi)
    valid = project_to_source(cur.points, T, K)[2]
    assert torch.equal(fused_valid_counts(cur.depth, K, T), valid.flatten(1).sum(1))
    for stride in (2, 3):  # every stride-th pixel in each direction, bounds of the full image
        assert torch.equal(fused_valid_counts(cur.depth, K, T, stride), valid[..., ::stride, ::stride].flatten(1).sum(1))
    with pytest.raises(ValueError, match="stride"):
        fused_valid_counts(cur.depth, K, T, 0)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_single_kept_pixel_threshold(dtype):
    """With one kept pixel, std = 0 and the pixel sits exactly at its own threshold mean + std, so
    M_std drops it: the fused energy is the reference's (0 in that direction), in float32 too."""
    (_, prev, cur), K, poses = _frames(3, 1, False, dtype=dtype)
    d = torch.zeros_like(cur.depth)
    d[..., H // 2, W // 2] = cur.depth[..., H // 2, W // 2]
    cur1 = prepare_frame(cur.image, d, K)
    terms = EnergyTerms(occlusion=False)
    xi = pose_log(pose_inverse(poses[1]) @ poses[2])[None].to(dtype) + 0.001
    e_ref = doc_energy(pair_problem(), xi, [prev, cur1], K, terms)
    objective = FusedObjective(pair_problem(), [prev, cur1], K, terms)
    e_fused = objective.value(xi)
    e_np, _ = objective.value_and_grad(xi.numpy())
    assert torch.allclose(e_fused, e_ref, rtol=1e-5, atol=1e-7)
    assert np.allclose(e_np, e_ref.double().numpy(), rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_two_kept_pixels_threshold(dtype, seed):
    """With two kept pixels, mean + std is exactly the larger error: M_std keeps only the smaller,
    in the reference and in both fused routes, in float32 too (the one-pass statistics of the
    kernels would otherwise leave the larger pixel to round-off)."""
    (_, prev, cur), K, poses = _frames(seed, 1, False, dtype=dtype)
    d = torch.zeros_like(cur.depth)
    for y, x in ((H // 2, W // 2), (H // 3, W // 4)):
        d[..., y, x] = cur.depth[..., y, x]
    cur2 = prepare_frame(cur.image, d, K)
    terms = EnergyTerms(occlusion=False)
    xi = pose_log(pose_inverse(poses[1]) @ poses[2])[None].to(dtype) + 0.002
    w = warp_term(prev, cur2, pose_exp(xi), K, terms)
    assert int(w.valid.sum()) == 2 and int((w.weight > 0).sum()) == 1
    e_ref = doc_energy(pair_problem(), xi, [prev, cur2], K, terms)
    objective = FusedObjective(pair_problem(), [prev, cur2], K, terms)
    e_fused = objective.value(xi)
    e_np, _ = objective.value_and_grad(xi.numpy())
    assert torch.allclose(e_fused, e_ref, rtol=1e-5, atol=1e-7)
    assert np.allclose(e_np, e_ref.double().numpy(), rtol=1e-5, atol=1e-7)


def test_channels_last_images_give_the_same_energy():
    """The fused packing reads images of any strides (a permuted HWC array is no longer copied to a
    contiguous one first): energy and gradient equal those of the contiguous image exactly."""
    (prev, cur, _), K, _ = _frames(5, 1, True, dtype=torch.float32)
    hwc = [f.image[0].permute(1, 2, 0).contiguous().permute(2, 0, 1)[None] for f in (prev, cur)]
    assert not hwc[0].is_contiguous()
    strided = [prepare_frame(i, f.depth, f.K, f.explain) for i, f in zip(hwc, (prev, cur))]
    xi = (XI_STEP.float() + 0.003)[None]
    terms = EnergyTerms()
    e1, g1 = FusedObjective(pair_problem(), [prev, cur], K.float(), terms).value_and_grad(xi.numpy())
    e2, g2 = FusedObjective(pair_problem(), strided, K.float(), terms).value_and_grad(xi.numpy())
    assert np.array_equal(e1, e2) and np.array_equal(g1, g2)
