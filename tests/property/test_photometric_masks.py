"""Truncation M_std and the occlusion masks, checked against direct and analytic computations."""

import numpy as np
import torch
from hypothesis import given, strategies as st

from docvo.geometry.se3 import pose_exp, pose_inverse
from docvo.correction.masks import occlusion_mask
from docvo.correction.photometric import erode_valid, masked_mean_std, truncation_mask
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes
from docvo.geometry.warp import clamp_to_image, project_to_source, sample_bilinear, unproject_target


@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.9))
def test_truncation_keeps_exactly_errors_below_mean_plus_std(seed, invalid_fraction):
    """M_std keeps E where E < mean + std of the *valid* errors, and nothing invalid."""
    g = torch.Generator().manual_seed(seed)
    E = torch.rand(2, 1, 9, 11, generator=g, dtype=torch.float64) ** 3
    valid = torch.rand(2, 1, 9, 11, generator=g) >= invalid_fraction
    keep = truncation_mask(E, valid)
    for b in range(2):
        e, v = E[b].numpy().ravel(), valid[b].numpy().ravel()
        if v.any():
            thr = e[v].mean() + e[v].std()  # population std
            expected = v & (e < thr)
        else:
            expected = np.zeros_like(v)
        assert (keep[b].numpy().ravel() == expected).all()


@given(st.lists(st.floats(0.0, 1.0, width=32, allow_subnormal=False), min_size=2, max_size=2, unique=True), st.sampled_from([torch.float32, torch.float64]))
def test_of_two_valid_errors_the_larger_is_always_dropped(pair, dtype):
    """With two valid errors a < b, mean + std = b exactly, so M_std keeps a and drops b, whatever
    the values and dtype (the statistics are exact in float64; in float32 round-off decided)."""
    E = torch.zeros(1, 1, 3, 4, dtype=dtype)
    valid = torch.zeros(1, 1, 3, 4, dtype=torch.bool)
    E[0, 0, 0, 1], E[0, 0, 2, 3] = pair
    valid[0, 0, 0, 1] = valid[0, 0, 2, 3] = True
    keep = truncation_mask(E, valid)
    small = (0, 1) if pair[0] < pair[1] else (2, 3)
    expected = torch.zeros_like(valid)
    expected[0, 0, small[0], small[1]] = True
    assert torch.equal(keep, expected)


def test_masked_statistics_ignore_invalid_pixels():
    """Changing invalid pixels changes neither the mean nor the std."""
    E = torch.rand(1, 1, 5, 5, dtype=torch.float64)
    valid = torch.zeros(1, 1, 5, 5, dtype=torch.bool)
    valid[..., :2, :] = True
    m1, s1 = masked_mean_std(E, valid)
    E2 = E.clone()
    E2[~valid] = 1e6
    m2, s2 = masked_mean_std(E2, valid)
    assert torch.equal(m1, m2) and torch.equal(s1, s2)


def test_erode_valid_drops_pixels_next_to_invalid_ones():
    """SSIM's 3x3 windows: a pixel stays valid only if its whole neighbourhood is valid."""
    valid = torch.ones(1, 1, 6, 6, dtype=torch.bool)
    valid[0, 0, 3, 3] = False
    er = erode_valid(valid)
    assert not er[0, 0, 2:5, 2:5].any() and er.sum() == 36 - 9


H, W = 48, 160
NEAR, FAR, STRIP = 2.0, 4.5, (-0.3, 0.1)


def _two_plane_pair(T_w_cur):
    K = default_intrinsics(H, W)
    planes = two_planes(seed=3, near=NEAR, far=FAR, strip=STRIP)
    _, d_prev, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
    _, d_cur, hit_cur = render_planes(planes, T_w_cur, K, H, W)
    return K, d_prev[None], d_cur[None], hit_cur


def _analytic_occlusion(T_w_cur, K, d_cur, hit_cur):
    """Pixels of the current frame on the far plane whose line of sight from the previous camera
    (at the world origin) crosses the near strip: they are hidden in the previous frame."""
    from docvo.geometry.camera import backproject

    X_c = backproject(d_cur[:, 0], K[None])[0]  # (H, W, 3) current-frame points
    X_w = X_c @ T_w_cur[:3, :3].T + T_w_cur[:3, 3]
    s = NEAR / X_w[..., 2]
    x_at_strip = s * X_w[..., 0]
    return (hit_cur == 1) & (x_at_strip >= STRIP[0]) & (x_at_strip <= STRIP[1])


def _masks(T_w_cur, form):
    K, d_prev, d_cur, hit_cur = _two_plane_pair(T_w_cur)
    T_prev_cur = T_w_cur  # previous camera at the world origin
    tgt = unproject_target(d_cur, K[None])
    uv, z, valid = project_to_source(tgt, T_prev_cur[None], K[None])
    sampled = sample_bilinear(d_prev, clamp_to_image(uv, H, W))
    keep = occlusion_mask(d_cur, sampled, z, form=form)
    # Samples whose bilinear footprint straddles the strip's silhouette blend the two depths.
    corners = [sample_bilinear(d_prev, clamp_to_image(uv + torch.tensor(o, dtype=uv.dtype), H, W)) for o in ((0, 0), (1, 0), (0, 1), (1, 1), (-1, 0), (0, -1))]
    straddle = (torch.stack(corners).amax(0) - torch.stack(corners).amin(0)) > 1e-6
    truth = _analytic_occlusion(T_w_cur, K, d_cur, hit_cur)
    return keep[0, 0], truth, (valid & ~straddle)[0, 0]


@given(st.floats(0.2, 0.5), st.sampled_from(["printed", "compensated"]))
def test_occlusion_masks_flag_exactly_the_occluded_band_under_lateral_motion(tx, form):
    """Two fronto-parallel planes, lateral motion: both forms flag exactly the analytic occluded band
    (away from the one-pixel blends at the strip's silhouette)."""
    T_w_cur = pose_exp(torch.tensor([0, 0, 0, tx, 0, 0], dtype=torch.float64))
    keep, truth, where = _masks(T_w_cur, form)
    assert truth[where].sum() > 20  # the configuration does occlude
    assert torch.equal(~keep[where], truth[where])


def test_printed_form_flags_visible_points_in_backward_warp_under_forward_motion():
    """Forward motion, backward warp (previous frame as target): the printed form drops the visible
    far plane (it compares with the wrong depth); the compensated form keeps it."""
    K = default_intrinsics(H, W)
    planes = two_planes(seed=3, near=NEAR, far=FAR, strip=STRIP)
    T_w_cur = pose_exp(torch.tensor([0, 0, 0, 0, 0, 0.5], dtype=torch.float64))
    _, d_prev, hit_prev = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
    _, d_cur, _ = render_planes(planes, T_w_cur, K, H, W)
    tgt = unproject_target(d_prev[None], K[None])
    uv, z, valid = project_to_source(tgt, pose_inverse(T_w_cur)[None], K[None])
    sampled = sample_bilinear(d_cur[None], clamp_to_image(uv, H, W))
    far_visible = valid[0, 0] & (hit_prev == 1)
    printed = occlusion_mask(d_prev[None], sampled, z, form="printed")[0, 0]
    compensated = occlusion_mask(d_prev[None], sampled, z, form="compensated")[0, 0]
    # Pixels of the far plane seen past the strip in both frames stay visible: truth is "keep".
    assert printed[far_visible].float().mean() < 0.05
    assert compensated[far_visible].float().mean() > 0.9


def test_far_pixels_are_always_kept():
    """D_tgt > d_m: the pixel is kept whatever the depth comparison says."""
    d_tgt = torch.tensor([[[[4.0, 6.0]]]])
    sampled = torch.tensor([[[[1.0, 1.0]]]])
    for form in ("printed", "compensated"):
        assert occlusion_mask(d_tgt, sampled, d_tgt, form=form, d_max=5.0).tolist() == [[[[False, True]]]]
