"""The numpy twin of the SO(3) exponential equals the torch one, and its Jacobian equals autograd's."""

import numpy as np
import torch
from hypothesis import given, strategies as st

from docvo.geometry.so3 import skew, skew_np, so3_exp, so3_exp_and_jacobian_np, so3_exp_np, so3_left_jacobian_np, vee
from docvo.testing import strategies as sd


def _autograd_jacobian(r: torch.Tensor) -> np.ndarray:
    """``(3, 3, 3)`` = ``dR/dr_k`` of :func:`so3_exp` at ``r (1, 3)`` by autograd, ``k`` first."""
    return torch.autograd.functional.jacobian(so3_exp, r)[0, :, :, 0, :].permute(2, 0, 1).numpy()


@given(st.one_of(sd.small_pose_vectors(1e-4, 0.1), sd.small_pose_vectors(0.5, 0.1), sd.small_pose_vectors(3.0, 0.1), sd.pose_vectors()))
def test_numpy_exp_and_jacobian_equal_torch_and_autograd(xi):
    """Both branches (|r| < 1e-3 Taylor, generic, angles near pi): R (with or without the
    Jacobian, the same matrix) equals so3_exp to 1e-14 and dR/dr its autograd
    Jacobian to 1e-12, float64."""
    r = xi[:3].to(torch.float64)[None]
    R, dR = so3_exp_and_jacobian_np(r.numpy())
    np.testing.assert_allclose(R, so3_exp(r).numpy(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(dR[0], _autograd_jacobian(r), rtol=0, atol=1e-12)
    # The exponential alone (the fused energy's chain) is the same matrix as the one with its Jacobian.
    np.testing.assert_array_equal(so3_exp_np(r.numpy()), R)


def test_numpy_jacobian_at_zero_is_the_generator():
    """At r = 0 the Jacobian is the skew generator (the Taylor branch), exactly as autograd gives it."""
    _, dR = so3_exp_and_jacobian_np(np.zeros((1, 3)))
    np.testing.assert_array_equal(dR[0], _autograd_jacobian(torch.zeros(1, 3, dtype=torch.float64)))


@given(sd.small_pose_vectors(3.0, 0.1))
def test_numpy_skew_equals_torch_skew(xi):
    """skew_np(r) == skew(r) exactly (the same matrix)."""
    r = xi[:3].to(torch.float64)[None]
    np.testing.assert_array_equal(skew_np(r.numpy()), skew(r).numpy())


#: The Taylor thresholds of docvo.geometry.so3: the Rodrigues coefficients' (1e-3 rad) and C's (1e-2).
_BRANCH_EDGES = st.sampled_from([1e-3, 1e-2]).flatmap(
    lambda a: st.floats(0.5, 2.0).map(lambda f: a * f))  # both sides of each Taylor threshold


@given(sd.unit_vectors(), st.one_of(sd.rotation_angles(), _BRANCH_EDGES))
def test_left_jacobian_columns_are_the_left_increments_of_the_exponential(axis, angle):
    """Column k of so3_left_jacobian_np(r) is vee(dR/dr_k R^T) with dR/dr_k from autograd through
    the torch so3_exp, to 1e-12 in float64: at angles near 0 (down to 1e-12) and near pi, and on
    both sides of the Taylor thresholds of the Rodrigues coefficients (1e-3) and of C (1e-2)."""
    r = (axis.to(torch.float64) * angle)[None]
    dR = torch.from_numpy(_autograd_jacobian(r))  # (k, 3, 3)
    R = so3_exp(r)[0]
    expected = torch.stack([vee(dR[k] @ R.T) for k in range(3)], -1)
    np.testing.assert_allclose(so3_left_jacobian_np(r.numpy())[0], expected.numpy(), rtol=0, atol=1e-12)


def test_left_jacobian_at_zero_is_the_identity():
    """J_l(0) = I exactly (the Taylor branch)."""
    np.testing.assert_array_equal(so3_left_jacobian_np(np.zeros((1, 3)))[0], np.eye(3))
