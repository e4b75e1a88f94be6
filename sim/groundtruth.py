"""Exact-geometry ground truth between two rendered frames: flow, occlusion, depth edges.

For a pair (prev = i-1, cur = i), every pixel (u, v) of the current frame with depth > 0 is
back-projected to its surface point, moved with its object from time i to time i-1 (identity
for static geometry), and projected into the previous camera at ``(u', v')`` with depth ``z'``.

* ``flow = (u' - u, v' - v)``; NaN where the current pixel has no geometry or ``z' <= 0``.
* ``occlusion``: the point lands inside the previous image but is hidden there behind other
  geometry: all four previous-frame pixels around ``(u', v')`` hold geometry nearer than
  ``z' (1 - rel_tol)``. Requiring all four makes a point on a continuous surface, whose four
  neighbours bracket ``z'``, never count as occluded, whatever the slant.
* ``straddle``: one of those four neighbours is a depth-edge pixel of the previous frame
  (``depth_edges``) or has no geometry, i.e. the bilinear footprint of ``(u', v')`` may mix
  surfaces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def backproject(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W) planar depth -> (H, W, 3) camera-frame points (x right, y down, z = depth)."""
    H, W = depth.shape
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    z = depth.astype(np.float64)
    return np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], axis=-1)


@dataclass
class PairGroundTruth:
    """Ground truth of pixels of the current frame with respect to the previous one.

    Attributes:
        flow: (H, W, 2) float32 (u' - u, v' - v); NaN where undefined.
        z_prev: (H, W) float32 depth of the surface point in the previous camera (NaN if undefined).
        in_view: (H, W) bool, the point lands inside the previous image in front of the camera.
        occlusion: (H, W) bool, in view but hidden behind other geometry in the previous frame.
        straddle: (H, W) bool, in view and its bilinear footprint touches a depth discontinuity.
    """

    flow: np.ndarray
    z_prev: np.ndarray
    in_view: np.ndarray
    occlusion: np.ndarray
    straddle: np.ndarray


def pair_ground_truth(depth_cur: np.ndarray, depth_prev: np.ndarray, K: np.ndarray,
                      T_w_cur: np.ndarray, T_w_prev: np.ndarray,
                      labels_cur: np.ndarray | None = None,
                      motions: dict[int, np.ndarray] | None = None,
                      rel_tol: float = 0.005) -> PairGroundTruth:
    """Flow and occlusion of the current frame's pixels with respect to the previous frame.

    Args:
        depth_cur, depth_prev: (H, W) planar depths (0 = no geometry) of frames i and i-1.
        K: (3, 3) intrinsics shared by both frames.
        T_w_cur, T_w_prev: (4, 4) camera-to-world poses (OpenCV).
        labels_cur: (H, W) int label ids of frame i, needed when ``motions`` is given.
        motions: label id -> (4, 4) world motion ``M = T_w_o(i-1) @ inv(T_w_o(i))`` of that
            label's object (maps its world points at time i to time i-1); other labels static.
        rel_tol: relative depth margin for "nearer" (covers depth-buffer precision).
    """
    H, W = depth_cur.shape
    p_cur = backproject(depth_cur, K).reshape(-1, 3)
    T_prev_w = np.linalg.inv(T_w_prev)
    T = np.broadcast_to(T_prev_w @ T_w_cur, (H * W, 4, 4)).copy()
    if motions:
        if labels_cur is None:
            raise ValueError("motions need labels_cur")
        flat_labels = labels_cur.reshape(-1)
        for label, M in motions.items():
            T[flat_labels == label] = T_prev_w @ M @ T_w_cur
    p_prev = np.einsum("nij,nj->ni", T[:, :3, :3], p_cur) + T[:, :3, 3]
    z = p_prev[:, 2]
    valid = (depth_cur.reshape(-1) > 0) & (z > 1e-6)
    with np.errstate(divide="ignore", invalid="ignore"):
        u2 = np.where(valid, K[0, 0] * p_prev[:, 0] / z + K[0, 2], np.nan)
        v2 = np.where(valid, K[1, 1] * p_prev[:, 1] / z + K[1, 2], np.nan)
    u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    flow = np.stack([u2.reshape(H, W) - u, v2.reshape(H, W) - v], axis=-1)
    in_view = valid & (u2 >= -0.5) & (u2 <= W - 0.5) & (v2 >= -0.5) & (v2 <= H - 0.5)

    occluded = np.zeros(H * W, bool)
    straddle = np.zeros(H * W, bool)
    idx = np.flatnonzero(in_view)
    if len(idx):
        x0, y0 = np.floor(u2[idx]).astype(int), np.floor(v2[idx]).astype(int)
        edges_prev = depth_edges(depth_prev)
        nearer, broken = [], []
        for dx in (0, 1):
            for dy in (0, 1):
                yy, xx = np.clip(y0 + dy, 0, H - 1), np.clip(x0 + dx, 0, W - 1)
                d = depth_prev[yy, xx].astype(np.float64)
                nearer.append((d > 0) & (d < z[idx] * (1.0 - rel_tol)))
                broken.append(edges_prev[yy, xx] | (d <= 0))
        occluded[idx] = np.stack(nearer).all(axis=0)
        straddle[idx] = np.stack(broken).any(axis=0)
    z_prev = np.where(valid, z, np.nan).reshape(H, W)
    return PairGroundTruth(flow.astype(np.float32), z_prev.astype(np.float32), in_view.reshape(H, W),
                           occluded.reshape(H, W), straddle.reshape(H, W))


def depth_edges(depth: np.ndarray, rel_threshold: float = 0.05) -> np.ndarray:
    """(H, W) bool: pixels at or next to a depth discontinuity.

    Inverse depth is affine in the pixel coordinates on any plane, so its second difference
    vanishes on planar surfaces however slanted (a road seen at grazing angles is not an edge).
    Along rows and along columns, pixel p and its two neighbours are marked when
    ``|1/z[p-1] - 2/z[p] + 1/z[p+1]| > rel_threshold / z[p]``, or when the three pixels mix
    geometry and "no geometry" (depth 0).
    """
    d = depth.astype(np.float64)
    has = d > 0
    inv = np.where(has, 1.0 / np.where(has, d, 1.0), 0.0)
    edge = np.zeros(d.shape, bool)
    for axis in (0, 1):
        a, b, c = (np.moveaxis(x, axis, 0) for x in (inv, inv, inv))
        ha = np.moveaxis(has, axis, 0)
        second = np.abs(a[:-2] - 2 * b[1:-1] + c[2:])
        mixed = (ha[:-2] != ha[1:-1]) | (ha[2:] != ha[1:-1])
        jump = mixed | (ha[1:-1] & (second > rel_threshold * b[1:-1]))
        e = np.moveaxis(edge, axis, 0)   # view: writes go to ``edge``
        e[:-2] |= jump
        e[1:-1] |= jump
        e[2:] |= jump
    return edge
