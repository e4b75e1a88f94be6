"""Sequence ground truth against an independent reference warp: photometric consistency,
flow, occlusion, dynamic objects, nuisances, determinism."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sim.groundtruth import depth_edges, pair_ground_truth
from sim.sequence import generate_sequence

pytestmark = pytest.mark.gl
SIZE = (208, 64)


# The reference: a small, independent numpy/OpenCV inverse warp (deliberately neither sim.groundtruth's
# nor docvo.geometry.warp's code).
def reference_warp(img_prev: np.ndarray, depth_cur: np.ndarray, T_prev_cur: np.ndarray,
                   K: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Warp the previous image into the current frame with current depth and T_prev_cur.

    Returns (warped (H, W, 3), valid (H, W), sample coordinates (H, W, 2)). Valid: depth > 0,
    transformed z > 1e-6, sample inside [0, W-1] x [0, H-1] (bilinear support in the image).
    """
    H, W = depth_cur.shape
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    z = depth_cur.astype(np.float64)
    pts = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], -1)
    q = pts @ T_prev_cur[:3, :3].T + T_prev_cur[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        us = K[0, 0] * q[..., 0] / q[..., 2] + K[0, 2]
        vs = K[1, 1] * q[..., 1] / q[..., 2] + K[1, 2]
    valid = (z > 0) & (q[..., 2] > 1e-6) & (us >= 0) & (us <= W - 1) & (vs >= 0) & (vs <= H - 1)
    mx = np.where(valid, us, -10).astype(np.float32)
    my = np.where(valid, vs, -10).astype(np.float32)
    warped = cv2.remap(img_prev, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    return warped, valid, np.stack([us, vs], -1)


def remap_with_flow(img_prev: np.ndarray, flow: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Warp the previous image into the current one along a flow field (H, W, 2) (NaN = none)."""
    H, W = flow.shape[:2]
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    us, vs = u + flow[..., 0], v + flow[..., 1]
    valid = np.isfinite(us) & np.isfinite(vs) & (us >= 0) & (us <= W - 1) & (vs >= 0) & (vs <= H - 1)
    mx = np.where(valid, us, -10).astype(np.float32)
    my = np.where(valid, vs, -10).astype(np.float32)
    return cv2.remap(img_prev, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT), valid


def photometric_errors(seq, i: int) -> dict[str, np.ndarray]:
    """Per-pixel L1 (mean over channels) of the GT-pose warp of frame i-1 into frame i, plus
    the masks the sim tests use."""
    T_prev_cur = np.linalg.inv(seq.poses[i - 1]) @ seq.poses[i]
    warped, valid, coords = reference_warp(seq.image(i - 1), seq.depth(i), T_prev_cur, seq.K)
    err = np.abs(warped - seq.image(i)).mean(axis=-1)
    gt = pair_ground_truth(seq.depth(i), seq.depth(i - 1), seq.K, seq.poses[i], seq.poses[i - 1])
    clean = valid & ~seq.occlusion(i) & ~depth_edges(seq.depth(i)) & ~gt.straddle
    return {"err": err, "valid": valid, "clean": clean, "coords": coords, "straddle": gt.straddle,
            "z_prev": gt.z_prev}

@pytest.fixture(scope="module")
def boxes_seq(gl_context):
    return generate_sequence("boxes", 4, SIZE, seed=1, scene_params={"texture_size": 128, "jitter_translation": 1.0},
                             progress=False)


@pytest.fixture(scope="module")
def moving_seq(gl_context):
    return generate_sequence("boxes", 3, SIZE, seed=2, baseline=None, progress=False,
                             scene_params={"n_moving": 2, "moving_speed": 6.0, "texture_size": 128})


def _median_clean_error(seq) -> list[float]:
    out = []
    for i in range(1, len(seq)):
        e = photometric_errors(seq, i)
        assert e["clean"].mean() > 0.3, "most pixels should be usable"
        out.append(float(np.median(e["err"][e["clean"]])))
    return out


@pytest.mark.parametrize("shading", ["flat", "lambertian"])
def test_static_warp_reproduces_current_image(boxes_seq, shading):
    """Flat/Lambertian static scene: warping frame i-1 into frame i with GT depth and GT pose
    reproduces frame i (median abs error < 0.02 on valid, non-occluded, non-edge pixels)."""
    seq = boxes_seq if shading == "flat" else generate_sequence(
        "boxes", 3, SIZE, seed=1, shading="lambertian", scene_params={"texture_size": 128}, progress=False)
    medians = _median_clean_error(seq)
    print(f"boxes {shading}: median |warp - image| per pair = {np.round(medians, 4).tolist()}")
    assert max(medians) < 0.02


def test_flow_is_the_warp_displacement(boxes_seq):
    """GT flow equals the reference warp's sample position minus the pixel (static scene)."""
    for i in range(1, len(boxes_seq)):
        e = photometric_errors(boxes_seq, i)
        H, W = e["valid"].shape
        grid = np.stack(np.meshgrid(np.arange(W), np.arange(H)), -1)
        flow = boxes_seq.flow(i)
        v = e["valid"]
        assert np.allclose(flow[v], (e["coords"] - grid)[v], atol=1e-3)
        assert np.all(np.isnan(flow[boxes_seq.depth(i) == 0]))


def test_occlusion_agrees_with_the_warp(boxes_seq):
    """Occluded pixels: the previous frame holds nearer geometry at the sample (depth test),
    and their photometric error is far above that of visible pixels; visible, clean pixels
    find their own surface there (interpolated depth agrees within 1 % for 99 % of them)."""
    total_occ = 0
    for i in range(1, len(boxes_seq)):
        e = photometric_errors(boxes_seq, i)
        occ = boxes_seq.occlusion(i)
        total_occ += occ.sum()
        coords = e["coords"]
        d_prev = boxes_seq.depth(i - 1)
        H, W = d_prev.shape
        ui = np.clip(np.round(coords[..., 0]).astype(int), 0, W - 1)
        vi = np.clip(np.round(coords[..., 1]).astype(int), 0, H - 1)
        nearest = d_prev[vi, ui]
        assert np.all(nearest[occ] < e["z_prev"][occ])
        vis = e["clean"]
        # inverse depth is affine on planes, so its bilinear interpolation is exact there
        inv_prev = np.where(d_prev > 0, 1.0 / np.maximum(d_prev, 1e-9), 0.0).astype(np.float32)
        inv_at = cv2.remap(inv_prev, coords[..., 0].astype(np.float32), coords[..., 1].astype(np.float32),
                           cv2.INTER_LINEAR)
        rel = np.abs(1.0 / inv_at[vis] - e["z_prev"][vis]) / e["z_prev"][vis]
        assert np.percentile(rel, 99) < 0.01
        if occ.sum() > 20:
            assert np.median(e["err"][occ & e["valid"]]) > 3 * np.median(e["err"][vis])
    assert total_occ > 20, "the boxes sequence should contain occlusions"


def test_dynamic_objects_flow_and_masks(moving_seq):
    """Moving boxes: the dynamic mask marks them, they are not explainable, and GT flow (which
    follows the objects' own motion) warps them consistently while the camera-only warp does not."""
    checked = 0
    for i in range(1, len(moving_seq)):
        dyn = moving_seq.dynamic_mask(i)
        assert not np.any(dyn & moving_seq.explainable_mask(i))
        if dyn.sum() < 30:
            continue
        checked += 1
        warped, valid = remap_with_flow(moving_seq.image(i - 1), moving_seq.flow(i))
        err = np.abs(warped - moving_seq.image(i)).mean(-1)
        core = dyn & valid & ~moving_seq.occlusion(i) & ~depth_edges(moving_seq.depth(i))
        # the bilinear footprint of a moving-object pixel must stay on the object in frame i-1
        core &= ~depth_edges(moving_seq.depth(i - 1))[
            np.clip(np.round(np.arange(dyn.shape[0])[:, None] + np.nan_to_num(moving_seq.flow(i)[..., 1])).astype(int), 0, dyn.shape[0] - 1),
            np.clip(np.round(np.arange(dyn.shape[1])[None, :] + np.nan_to_num(moving_seq.flow(i)[..., 0])).astype(int), 0, dyn.shape[1] - 1)]
        T_prev_cur = np.linalg.inv(moving_seq.poses[i - 1]) @ moving_seq.poses[i]
        static_warp, svalid, _ = reference_warp(moving_seq.image(i - 1), moving_seq.depth(i), T_prev_cur, moving_seq.K)
        static_err = np.abs(static_warp - moving_seq.image(i)).mean(-1)
        assert core.sum() > 10
        assert np.median(err[core]) < 0.02
        assert np.median(static_err[core & svalid]) > 0.05
    assert checked >= 1, "a moving box should be in view"


def test_same_seed_bit_identical_and_seed_matters():
    """Same seed and parameters: bit-identical images; another seed gives another sequence."""
    kw = dict(scene_params={"texture_size": 64}, noise_std=0.02, exposure_std=0.1, progress=False)
    a = generate_sequence("boxes", 2, (64, 24), seed=5, **kw)
    b = generate_sequence("boxes", 2, (64, 24), seed=5, **kw)
    c = generate_sequence("boxes", 2, (64, 24), seed=6, **kw)
    for i in range(2):
        assert np.array_equal(a.images_uint8[i], b.images_uint8[i])
        assert np.array_equal(a.images_right_uint8[i], b.images_right_uint8[i])
        assert np.array_equal(a.depth(i), b.depth(i))
    assert not np.array_equal(a.images_uint8[1], c.images_uint8[1])


def test_nuisances_change_images_but_not_geometry():
    """Exposure and noise alter pixel values only; lighting change needs a lit mode."""
    kw = dict(scene_params={"texture_size": 64}, progress=False, baseline=None)
    clean = generate_sequence("boxes", 2, (64, 24), seed=0, **kw)
    noisy = generate_sequence("boxes", 2, (64, 24), seed=0, exposure_std=0.2, noise_std=0.03, **kw)
    assert np.array_equal(clean.depth(1), noisy.depth(1))
    assert np.abs(clean.image(1) - noisy.image(1)).mean() > 0.01
    lit = generate_sequence("boxes", 2, (64, 24), seed=0, shading="lambertian",
                            light_azimuth_deg_per_frame=30.0, **kw)
    assert np.abs(lit.image(0) - lit.image(1)).mean() > 0.005
    with pytest.raises(ValueError, match="lighting changes need"):
        generate_sequence("boxes", 2, (64, 24), seed=0, light_intensity_std=0.1, **kw)


def test_stereo_right_image_is_the_left_camera_shifted_by_the_baseline(boxes_seq):
    """The right image equals the left image warped by T_right_left = translate(-b, 0, 0)
    (median error < 0.02): right camera at +x of the left."""
    T_right_left = np.eye(4)
    T_right_left[0, 3] = -boxes_seq.baseline
    # warp the right image into the left frame with the left depth: source = right
    warped, valid, _ = reference_warp(boxes_seq.image_right(0), boxes_seq.depth(0), T_right_left, boxes_seq.K)
    gt = pair_ground_truth(boxes_seq.depth(0), boxes_seq.depth(0), boxes_seq.K, np.eye(4), np.eye(4))
    clean = valid & ~depth_edges(boxes_seq.depth(0)) & ~gt.straddle
    err = np.abs(warped - boxes_seq.image(0)).mean(-1)
    assert np.median(err[clean]) < 0.02
    wrong, wvalid, _ = reference_warp(boxes_seq.image_right(0), boxes_seq.depth(0), np.linalg.inv(T_right_left), boxes_seq.K)
    assert np.median(np.abs(wrong - boxes_seq.image(0)).mean(-1)[wvalid & clean]) > 0.04


def test_bad_options_raise():
    with pytest.raises(ValueError, match="unknown sequence option"):
        generate_sequence("boxes", 2, (64, 24), seed=0, shadingg="flat")
    with pytest.raises(ValueError, match="trajectory has"):
        generate_sequence("boxes", 2, (64, 24), seed=0, trajectory=np.tile(np.eye(4), (3, 1, 1)))


@pytest.mark.parametrize("scene, params", [
    ("street", {"texture_size": 256, "n_moving_cars": 0}),
    ("room", {"texture_size": 256}),
])
def test_big_scenes_photometric_consistency(scene, params):
    """street and room, flat shading, static: GT-pose warp median error < 0.02 (figures printed)."""
    seq = generate_sequence(scene, 4, SIZE, seed=0, scene_params=params, baseline=None, progress=False)
    medians = _median_clean_error(seq)
    print(f"{scene} flat {SIZE[0]}x{SIZE[1]}: median |warp - image| per pair = {np.round(medians, 4).tolist()}")
    assert max(medians) < 0.02


def test_street_moving_cars_and_glossy_masks():
    """street with moving cars, specular shading: cars are dynamic, glossy parked cars are not
    explainable, and no dynamic pixel is explainable."""
    seq = generate_sequence("street", 3, SIZE, seed=0, shading="specular", baseline=None, progress=False,
                            scene_params={"texture_size": 128, "n_moving_cars": 2, "parked_car_prob": 1.0})
    dyn, expl, has = seq.dynamic_mask(2), seq.explainable_mask(2), seq.depth(2) > 0
    assert dyn.sum() > 0 and not np.any(dyn & expl)
    assert (has & ~dyn & ~expl).sum() > 0, "glossy parked cars are static but not explainable"


def test_docvo_inverse_warp_agrees_on_rendered_data():
    """Cross-package conventions: docvo.geometry.warp.inverse_warp on a rendered street pair matches the
    reference warp and reproduces the current image (median < 0.02 on clean pixels)."""
    torch = pytest.importorskip("torch")
    warp = pytest.importorskip("docvo.geometry.warp")
    seq = generate_sequence("street", 2, SIZE, seed=0, baseline=None, progress=False,
                            scene_params={"texture_size": 128})
    e = photometric_errors(seq, 1)
    T_prev_cur = np.linalg.inv(seq.poses[0]) @ seq.poses[1]
    img = torch.from_numpy(seq.image(0)).permute(2, 0, 1)[None].double()
    depth = torch.from_numpy(seq.depth(1))[None, None].double()
    out, valid = warp.inverse_warp(img, depth, torch.from_numpy(T_prev_cur)[None], torch.from_numpy(seq.K))
    out = out[0].permute(1, 2, 0).numpy()
    ref, ref_valid, _ = reference_warp(seq.image(0), seq.depth(1), T_prev_cur, seq.K)
    both = e["clean"] & valid[0, 0].numpy()
    assert np.abs(out[both] - ref[both]).max() < 1e-3
    assert np.median(np.abs(out - seq.image(1)).mean(-1)[both]) < 0.02
