"""Properties of the rotation exponential and logarithm (docvo.geometry.so3)."""

import math

import torch
from hypothesis import given

from docvo.geometry.so3 import so3_exp, so3_log
from docvo.testing import strategies as sd


def test_exp_jacobian_at_zero_is_the_generator():
    """d R(r) / d r_k at r = 0 is the k-th so(3) generator (Monodepth2's rot_from_axisangle gives 0)."""
    r = torch.zeros(3, dtype=torch.float64, requires_grad=True)
    J = torch.autograd.functional.jacobian(so3_exp, r)  # (3, 3, 3)
    for k in range(3):
        e = torch.zeros(3, dtype=torch.float64)
        e[k] = 1
        G = torch.tensor([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]], dtype=torch.float64)
        assert torch.allclose(J[..., k], G, atol=1e-12)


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
