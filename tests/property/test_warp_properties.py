"""Properties of inverse warping (docvo.geometry.warp)."""

import math

import numpy as np
import torch
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from docvo.geometry.se3 import pose_exp
from docvo.geometry.warp import EDGE_TOL, inverse_warp, project_to_source, unproject_target
from docvo.testing import strategies as sd

H, W = 12, 16


@given(sd.intrinsics(H, W), sd.depth_maps(H, W), sd.images(H, W), st.sampled_from([torch.float32, torch.float64]))
def test_identity_pose_warps_image_onto_itself(K, depth, image, dtype):
    """With T = I every pixel is valid and the warp reproduces the image (float tolerance)."""
    T = torch.eye(4, dtype=dtype)[None]
    warped, valid = inverse_warp(image[None].to(dtype), depth[None].to(dtype), T, K.to(dtype))
    assert valid.all()
    tol = 1e-5 if dtype == torch.float32 else 1e-10
    assert (warped - image[None].to(dtype)).abs().max() < tol


@given(st.floats(1.0, 20.0), st.floats(-0.5, 0.5), sd.intrinsics(H, W))
def test_fronto_parallel_translation_shifts_by_fx_tx_over_z(Z, tx, K):
    """A plane at depth Z moved by t_x lands fx t_x / Z pixels away: the warp is a pure shift."""
    depth = torch.full((1, 1, H, W), Z, dtype=torch.float64)
    T = pose_exp(torch.tensor([0, 0, 0, tx, 0, 0], dtype=torch.float64))[None]
    uv, z, _ = project_to_source(unproject_target(depth, K[None]), T, K[None])
    u = torch.arange(W, dtype=torch.float64)
    assert torch.allclose(uv[0, ..., 0], u + K[0, 0] * tx / Z, atol=1e-9)
    assert torch.allclose(uv[0, ..., 1], torch.arange(H, dtype=torch.float64)[:, None].expand(H, W), atol=1e-9)
    # And the sampled image is the horizontally interpolated source.
    img = torch.arange(W, dtype=torch.float64).expand(1, 1, H, W).clone()
    warped, valid = inverse_warp(img, depth, T, K)
    shift = K[0, 0].item() * tx / Z
    # Valid samples within EDGE_TOL outside the border read the border pixel (documented clamp).
    expected = (u + shift).clamp(0, W - 1).expand(1, 1, H, W)
    assert torch.allclose(warped[valid], expected[valid], atol=1e-9)


def _reference_warp(image, depth, T, K):
    """Independent per-pixel loop: back-project, transform, project, bilinear by hand."""
    img, d, T, K = (x.numpy() for x in (image[0], depth[0, 0], T[0], K))
    out = np.zeros_like(img)
    valid = np.zeros(d.shape, bool)
    Kinv = np.linalg.inv(K)
    for v in range(H):
        for u in range(W):
            if d[v, u] <= 0:
                continue
            X = d[v, u] * Kinv @ np.array([u, v, 1.0])
            Y = T[:3, :3] @ X + T[:3, 3]
            if Y[2] <= 1e-3:
                continue
            p = K @ Y
            x, y = p[0] / p[2], p[1] / p[2]
            if not (0 <= x <= W - 1 and 0 <= y <= H - 1):
                continue
            x0, y0 = min(int(math.floor(x)), W - 2), min(int(math.floor(y)), H - 2)
            ax, ay = x - x0, y - y0
            out[:, v, u] = (
                (1 - ax) * (1 - ay) * img[:, y0, x0]
                + ax * (1 - ay) * img[:, y0, x0 + 1]
                + (1 - ax) * ay * img[:, y0 + 1, x0]
                + ax * ay * img[:, y0 + 1, x0 + 1]
            )
            valid[v, u] = True
    return out, valid


@given(sd.intrinsics(H, W), sd.depth_maps(H, W, min_depth=2.0, max_depth=20.0), sd.images(H, W), sd.small_pose_vectors())
def test_warp_matches_independent_reference(K, depth, image, xi):
    """inverse_warp equals a per-pixel numpy reference (validity and values)."""
    T = pose_exp(xi)[None]
    warped, valid = inverse_warp(image[None], depth[None], T, K)
    ref, ref_valid = _reference_warp(image[None], depth[None], T, K)
    # Within EDGE_TOL of the border the warp clamps (round-off allowance); compare the rest.
    uv, _, _ = project_to_source(unproject_target(depth[None], K[None]), T, K[None])
    u, v = uv[0, ..., 0], uv[0, ..., 1]
    tol = 2 * EDGE_TOL
    near_border = (u.abs() < tol) | ((u - (W - 1)).abs() < tol) | (v.abs() < tol) | ((v - (H - 1)).abs() < tol)
    agree = (valid[0, 0].numpy() == ref_valid) | near_border.numpy()
    assert agree.all()
    both = valid[0, 0].numpy() & ref_valid
    assert np.allclose(warped[0].numpy()[:, both & ~near_border.numpy()], ref[:, both & ~near_border.numpy()], atol=1e-10)


def test_invalid_where_depth_zero_or_behind_camera():
    """Zero target depth, points behind the source camera and samples outside are all invalid."""
    K = torch.tensor([[10.0, 0, 7.5], [0, 10.0, 5.5], [0, 0, 1]], dtype=torch.float64)
    depth = torch.full((1, 1, H, W), 2.0, dtype=torch.float64)
    depth[..., :3] = 0
    img = torch.rand(1, 3, H, W, dtype=torch.float64)
    _, valid = inverse_warp(img, depth, torch.eye(4, dtype=torch.float64)[None], K)
    assert not valid[..., :3].any() and valid[..., 3:].all()
    behind = pose_exp(torch.tensor([0, 0, 0, 0, 0, -3.0], dtype=torch.float64))[None]
    _, valid = inverse_warp(img, depth, behind, K)
    assert not valid.any()
    aside = pose_exp(torch.tensor([0, 0, 0, 100.0, 0, 0], dtype=torch.float64))[None]
    warped, valid = inverse_warp(img, depth, aside, K)
    assert not valid.any() and (warped == 0).all()


def _warp_at_pixels(image, depth, K, keep):
    """``x (6,) -> `` the warped image under ``exp(x)`` at the pixels ``keep (1, H, W)``, ``(M, 3)``."""

    def f(x):
        warped, _ = inverse_warp(image[None], depth[None], pose_exp(x)[None], K)
        return warped.permute(0, 2, 3, 1)[keep]

    return f


@given(sd.intrinsics(H, W), sd.depth_maps(H, W, min_depth=3.0, max_depth=10.0), sd.images(H, W), sd.small_pose_vectors(0.02, 0.1))
def test_gradcheck_warped_image_wrt_pose(off_kink_pixels, K, depth, image, xi):
    """gradcheck of the warped image w.r.t. (r, t) in float64, samples kept off integer kinks.
    gradcheck's fast mode: it compares ``u^T J v`` of autograd's and the finite-difference Jacobian
    for random ``u, v``, so a wrong entry anywhere in ``J`` fails it (the full Jacobian is compared
    in the next test, on one drawn example; it costs one backward pass per output entry)."""
    keep = off_kink_pixels(depth[None], K, pose_exp(xi)[None])
    assume(keep.sum() >= 10)
    f = _warp_at_pixels(image, depth, K, keep)
    assert torch.autograd.gradcheck(f, (xi.clone().requires_grad_(True),), eps=1e-7, atol=1e-5, fast_mode=True)


@settings(max_examples=2)
@given(sd.intrinsics(H, W), sd.depth_maps(H, W, min_depth=3.0, max_depth=10.0), sd.images(H, W), sd.small_pose_vectors(0.02, 0.1))
def test_gradcheck_warped_image_wrt_pose_full_jacobian(off_kink_pixels, at_most_pixels, K, depth, image, xi):
    """The same, entry by entry (gradcheck's slow mode) at up to 48 smooth pixels spread over the image."""
    keep = at_most_pixels(off_kink_pixels(depth[None], K, pose_exp(xi)[None]))
    assume(keep.sum() >= 10)
    f = _warp_at_pixels(image, depth, K, keep)
    assert torch.autograd.gradcheck(f, (xi.clone().requires_grad_(True),), eps=1e-7, atol=1e-5)
