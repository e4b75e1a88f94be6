"""Properties of the pose exponential/logarithm and rigid-transform algebra (docvo.geometry.se3)."""

import math

import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.geometry.se3 import pose_compose, pose_exp, pose_inverse, pose_log
from docvo.testing import strategies as sd

EYE4 = torch.eye(4, dtype=torch.float64)


def _same_rotation_vector(a: torch.Tensor, b: torch.Tensor) -> bool:
    """Equal, or both of angle ~pi (where r and -r are the same rotation)."""
    if torch.allclose(a, b, atol=1e-9):
        return True
    return bool(a.norm() > math.pi - 1e-6 and torch.allclose(a, -b, atol=1e-9))


@given(sd.pose_vectors())
def test_log_inverts_exp_in_principal_range(xi):
    """pose_log(pose_exp(xi)) == xi for |r| <= pi (angles near 0 and near pi included)."""
    out = pose_log(pose_exp(xi))
    assert torch.allclose(out[3:], xi[3:], atol=1e-12)
    assert _same_rotation_vector(out[:3], xi[:3]), (xi, out)


@given(sd.pose_vectors())
def test_exp_gives_proper_rotation(xi):
    """R(r) is orthonormal with det +1 for every r."""
    R = pose_exp(xi)[:3, :3]
    assert torch.allclose(R @ R.T, torch.eye(3, dtype=torch.float64), atol=1e-12)
    assert abs(torch.linalg.det(R).item() - 1) < 1e-12


@given(sd.pose_vectors())
def test_inverse(xi):
    """T @ inv(T) == inv(T) @ T == I."""
    T = pose_exp(xi)
    assert torch.allclose(T @ pose_inverse(T), EYE4, atol=1e-12)
    assert torch.allclose(pose_inverse(T) @ T, EYE4, atol=1e-12)


@given(sd.pose_vectors(), sd.pose_vectors(), sd.pose_vectors())
def test_composition_is_associative(a, b, c):
    """(A B) C == A (B C)."""
    A, B, C = pose_exp(a), pose_exp(b), pose_exp(c)
    assert torch.allclose(pose_compose(pose_compose(A, B), C), pose_compose(A, pose_compose(B, C)), atol=1e-10)


def test_batched_over_leading_dimensions_and_float32():
    """Functions broadcast over any leading dims, and float32 stays float32."""
    xi = torch.randn(2, 3, 6)
    T = pose_exp(xi)
    assert T.shape == (2, 3, 4, 4) and T.dtype == torch.float32
    assert pose_log(T).shape == (2, 3, 6)
    assert torch.allclose(pose_exp(pose_log(T)), T, atol=1e-5)


@given(st.sampled_from([0.0, 1e-10, 1e-7, 1e-4, 5e-4, 2e-3]), sd.unit_vectors(), sd.translations(1.0))
def test_gradcheck_exp_near_zero(angle, axis, t):
    """gradcheck of pose_exp in float64 at r = 0, at tiny |r| (Taylor branch) and just above it."""
    xi = torch.cat([axis * angle, t]).requires_grad_(True)
    assert torch.autograd.gradcheck(pose_exp, (xi,), eps=1e-7, atol=1e-6)


@given(sd.pose_vectors(max_angle=3.0))
def test_gradcheck_exp_generic(xi):
    """gradcheck of pose_exp in float64 at generic r."""
    assert torch.autograd.gradcheck(pose_exp, (xi.clone().requires_grad_(True),), eps=1e-7, atol=1e-6)
