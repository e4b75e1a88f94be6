"""Properties of the pose exponential/logarithm and rigid-transform algebra (docvo.geometry)."""

import math

import torch
from hypothesis import given, strategies as st

from docvo.geometry.se3 import pose_compose, pose_exp, pose_inverse, pose_log
from docvo.geometry.so3 import so3_exp, so3_log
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


def test_exp_jacobian_at_zero_is_the_generator():
    """d R(r) / d r_k at r = 0 is the k-th so(3) generator (Monodepth2's rot_from_axisangle gives 0)."""
    r = torch.zeros(3, dtype=torch.float64, requires_grad=True)
    J = torch.autograd.functional.jacobian(so3_exp, r)  # (3, 3, 3)
    for k in range(3):
        e = torch.zeros(3, dtype=torch.float64)
        e[k] = 1
        G = torch.tensor([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]], dtype=torch.float64)
        assert torch.allclose(J[..., k], G, atol=1e-12)


@given(st.sampled_from([0.0, 1e-10, 1e-7, 1e-4, 5e-4, 2e-3]), sd.unit_vectors(), sd.translations(1.0))
def test_gradcheck_exp_near_zero(angle, axis, t):
    """gradcheck of pose_exp in float64 at r = 0, at tiny |r| (Taylor branch) and just above it."""
    xi = torch.cat([axis * angle, t]).requires_grad_(True)
    assert torch.autograd.gradcheck(pose_exp, (xi,), eps=1e-7, atol=1e-6)


@given(sd.pose_vectors(max_angle=3.0))
def test_gradcheck_exp_generic(xi):
    """gradcheck of pose_exp in float64 at generic r."""
    assert torch.autograd.gradcheck(pose_exp, (xi.clone().requires_grad_(True),), eps=1e-7, atol=1e-6)


@given(sd.rotation_vectors())
def test_so3_log_finite_and_exact_near_pi(r):
    """so3_log is finite everywhere and exp(log(R)) == R, including within 1e-9 of pi."""
    R = so3_exp(r)
    out = so3_log(R)
    assert torch.isfinite(out).all()
    assert torch.allclose(so3_exp(out), R, atol=1e-10)


def test_log_rejects_nothing_at_exact_pi():
    """At exactly pi the logarithm returns a vector of norm pi (sign arbitrary)."""
    for axis in torch.eye(3, dtype=torch.float64):
        out = so3_log(so3_exp(axis * math.pi))
        assert abs(out.norm().item() - math.pi) < 1e-12
        assert torch.allclose(out.abs(), axis * math.pi, atol=1e-12)
