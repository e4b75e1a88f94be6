"""The numpy twin of the SO(3) exponential equals the torch one, and its Jacobian equals autograd's."""

import numpy as np
import torch
from hypothesis import given, strategies as st

from docvo.geometry.so3 import skew, skew_np, so3_exp, so3_exp_and_jacobian_np
from docvo.testing import strategies as sd


def _autograd_jacobian(r: torch.Tensor) -> np.ndarray:
    """``(3, 3, 3)`` = ``dR/dr_k`` of :func:`so3_exp` at ``r (1, 3)`` by autograd, ``k`` first."""
    return torch.autograd.functional.jacobian(so3_exp, r)[0, :, :, 0, :].permute(2, 0, 1).numpy()


@given(st.one_of(sd.small_pose_vectors(1e-4, 0.1), sd.small_pose_vectors(0.5, 0.1), sd.small_pose_vectors(3.0, 0.1)))
def test_numpy_exp_and_jacobian_equal_torch_and_autograd(xi):
    """Both branches (|r| < 1e-3 Taylor, generic): R equals so3_exp to 1e-14 and dR/dr its autograd
    Jacobian to 1e-12, float64."""
    r = xi[:3].to(torch.float64)[None]
    R, dR = so3_exp_and_jacobian_np(r.numpy())
    np.testing.assert_allclose(R, so3_exp(r).numpy(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(dR[0], _autograd_jacobian(r), rtol=0, atol=1e-12)


def test_numpy_jacobian_at_zero_is_the_generator():
    """At r = 0 the Jacobian is the skew generator (the Taylor branch), exactly as autograd gives it."""
    _, dR = so3_exp_and_jacobian_np(np.zeros((1, 3)))
    np.testing.assert_array_equal(dR[0], _autograd_jacobian(torch.zeros(1, 3, dtype=torch.float64)))


@given(sd.small_pose_vectors(3.0, 0.1))
def test_numpy_skew_equals_torch_skew(xi):
    """skew_np(r) == skew(r) exactly (the same matrix)."""
    r = xi[:3].to(torch.float64)[None]
    np.testing.assert_array_equal(skew_np(r.numpy()), skew(r).numpy())
