"""Contracts of docvo.data.undistortion.Undistorter: a no-op without distortion, the inverse of
OpenCV's radial-tangential model with the same ``K``, depth never blended, bad cameras refused."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from docvo.data.undistortion import Undistorter

W, H = 64, 48
K = np.array([[50.0, 0.0, 31.5], [0.0, 50.0, 23.5], [0.0, 0.0, 1.0]])
DIST = np.array([-0.2, 0.05, 0.001, -0.002])


def _distort(u: float, v: float) -> tuple[float, float]:
    """Where the raw (distorted) camera records the ideal pixel ``(u, v)``."""
    ray = np.linalg.inv(K) @ np.array([u, v, 1.0])
    raw, _ = cv2.projectPoints(ray[None], np.zeros(3), np.zeros(3), K, DIST)
    return tuple(raw[0, 0])


def test_zero_coefficients_are_a_no_op_returning_the_same_array():
    """Without distortion the undistorter is inactive and hands back the very array it was given."""
    und = Undistorter(K, np.zeros(5), (W, H))
    img = np.random.default_rng(0).random((H, W, 3), dtype=np.float32)
    depth = img[..., 0].copy()
    assert not und.active and und.image(img) is img and und.depth(depth) is depth


def test_each_ideal_pixel_reads_the_raw_image_where_the_camera_recorded_it():
    """Undistorting ramps ``raw = u`` and ``raw = v`` (which bilinear sampling reproduces exactly)
    gives, at ideal pixel ``(u, v)``, the raw position that OpenCV's model records it at."""
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
    und = Undistorter(K, DIST, (W, H))
    out_u, out_v = und.image(xx), und.image(yy)
    for u, v in ((8, 6), (32, 24), (55, 40)):
        ru, rv = _distort(u, v)
        assert abs(out_u[v, u] - ru) < 1e-3 and abs(out_v[v, u] - rv) < 1e-3
    ru, rv = _distort(8, 6)
    assert np.hypot(ru - 8, rv - 6) > 0.5  # the distortion did move that corner pixel


def test_depth_takes_only_values_it_had_and_zero_outside():
    """Depth is remapped by nearest neighbour: every output value is one of the raw values or 0
    (pixels that map outside the raw image), never a blend across an edge."""
    depth = np.where(np.arange(W)[None, :] < W // 2, 2.0, 7.0).astype(np.float32).repeat(H, 0).reshape(H, W)
    out = Undistorter(K, np.array([0.4, 0.1, 0.0, 0.0, 0.0]), (W, H)).depth(depth)
    assert set(np.unique(out)) <= {0.0, 2.0, 7.0} and (out == 0).any() and (out > 0).mean() > 0.5


@pytest.mark.parametrize("K_bad,dist,match", [
    (np.eye(2), DIST, r"K must be a \(3, 3\) matrix, got shape \(2, 2\)"),
    # a finite-check failure named the shape only ("got shape (3, 3)"), which is right
    (np.full((3, 3), np.nan), DIST, r"K must be finite, got \[\[nan, nan, nan\]"),
    (K, np.zeros(3), "4 or 5 finite coefficients"),
    (K, np.array([0.1, np.inf, 0.0, 0.0]), "4 or 5 finite coefficients"),
])
def test_a_bad_camera_is_refused_naming_what_is_wrong(K_bad, dist, match):
    """A K that is not a finite 3x3 matrix, or not 4-5 finite coefficients, is a ValueError saying so."""
    with pytest.raises(ValueError, match=match):
        Undistorter(K_bad, dist, (W, H))
