"""The occlusion masks (docvo.correction.masks), checked against the analytic occlusion of two planes."""

import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.masks import occlusion_mask
from docvo.geometry.se3 import pose_exp, pose_inverse
from docvo.geometry.warp import clamp_to_image, project_to_source, sample_bilinear, unproject_target
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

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
