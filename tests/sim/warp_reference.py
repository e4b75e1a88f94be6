"""A small, independent numpy/OpenCV inverse warp used as the reference in the sim tests
(deliberately not ``sim.groundtruth`` nor ``docvo.geometry.warp``)."""

from __future__ import annotations

import cv2
import numpy as np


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
    from sim.groundtruth import depth_edges, pair_ground_truth

    T_prev_cur = np.linalg.inv(seq.poses[i - 1]) @ seq.poses[i]
    warped, valid, coords = reference_warp(seq.image(i - 1), seq.depth(i), T_prev_cur, seq.K)
    err = np.abs(warped - seq.image(i)).mean(axis=-1)
    gt = pair_ground_truth(seq.depth(i), seq.depth(i - 1), seq.K, seq.poses[i], seq.poses[i - 1])
    clean = valid & ~seq.occlusion(i) & ~depth_edges(seq.depth(i)) & ~gt.straddle
    return {"err": err, "valid": valid, "clean": clean, "coords": coords, "straddle": gt.straddle,
            "z_prev": gt.z_prev}
