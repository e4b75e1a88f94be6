"""The hypothesis strategies keep their promises: unit vectors, bounded angles, valid intrinsics,
depth and images in range, sub-pixel positions away from integers."""

import math

import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.testing import strategies as sd


@given(sd.unit_vectors())
def test_unit_vectors_have_norm_one(v):
    assert v.shape == (3,) and v.dtype == torch.float64 and abs(float(v.norm()) - 1) < 1e-12


@given(st.floats(1e-3, math.pi).flatmap(lambda m: st.tuples(st.just(m), sd.rotation_vectors(m))))
def test_rotation_vectors_stay_within_the_angle(case):
    max_angle, r = case
    assert r.shape == (3,) and float(r.norm()) <= max_angle + 1e-12


@given(sd.pose_vectors(max_angle=0.5, max_translation=2.0))
def test_pose_vectors_are_rotation_then_translation(xi):
    assert xi.shape == (6,) and float(xi[:3].norm()) <= 0.5 + 1e-12 and float(xi[3:].abs().max()) <= 2.0


@given(sd.intrinsics(24, 32))
def test_intrinsics_are_pinhole_with_positive_focal_lengths(K):
    assert K.shape == (3, 3) and K[0, 0] > 0 and K[1, 1] > 0 and K[0, 1] == 0 and K[2].tolist() == [0, 0, 1]
    assert 0.4 * 32 - 1e-9 <= float(K[0, 0]) <= 1.5 * 32 + 1e-9 and 0.9 - 1e-12 <= float(K[1, 1] / K[0, 0]) <= 1.1 + 1e-12


@given(sd.depth_maps(8, 12, min_depth=1.0, max_depth=20.0), sd.images(8, 12))
def test_depth_and_images_are_in_range(depth, image):
    assert depth.shape == (1, 8, 12) and float(depth.min()) >= 1.0 and float(depth.max()) <= 20.0
    assert image.shape == (3, 8, 12) and float(image.min()) >= 0 and float(image.max()) <= 1


@given(sd.subpixel(2.0, 9.0, margin=0.2))
def test_subpixel_positions_keep_away_from_integers(x):
    assert 2.0 <= x <= 9.0 and 0.2 - 1e-12 <= x - math.floor(x) <= 0.8 + 1e-12
