"""The numpy twins of pose_inverse and pose_compose equal the torch ones, and their vector-Jacobian
products equal autograd's."""

import numpy as np
import torch
from hypothesis import given, strategies as st

from docvo.geometry.se3 import (
    pose_compose,
    pose_compose_np,
    pose_compose_np_vjp,
    pose_exp,
    pose_inverse,
    pose_inverse_np,
    pose_inverse_np_vjp,
)

poses = st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6).map(lambda v: pose_exp(torch.tensor([v], dtype=torch.float64)))
grads = st.integers(0, 10_000).map(lambda s: torch.randn(1, 3, 4, generator=torch.Generator().manual_seed(s), dtype=torch.float64))


def _blocks(T: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    return T[:, :3, :3].numpy(), T[:, :3, 3].numpy()


@given(poses, grads)
def test_inverse_twin_and_vjp(T, G):
    """pose_inverse_np == pose_inverse (1e-15); its vjp == autograd's gradient of <G, inv(T)[:3]>."""
    R, t = _blocks(T)
    Ri, ti = pose_inverse_np(R, t)
    Ti = pose_inverse(T)
    np.testing.assert_allclose(Ri, Ti[:, :3, :3].numpy(), atol=1e-15)
    np.testing.assert_allclose(ti, Ti[:, :3, 3].numpy(), atol=1e-15)
    T_ = T.clone().requires_grad_(True)
    (g,) = torch.autograd.grad((pose_inverse(T_)[:, :3] * G).sum(), T_)
    GR, Gt = pose_inverse_np_vjp(R, t, G[:, :, :3].numpy(), G[:, :, 3].numpy())
    np.testing.assert_allclose(GR, g[:, :3, :3].numpy(), atol=1e-12)
    np.testing.assert_allclose(Gt, g[:, :3, 3].numpy(), atol=1e-12)


@given(poses, poses, grads)
def test_compose_twin_and_vjp(T_ab, T_bc, G):
    """pose_compose_np == pose_compose (1e-14); its vjp == autograd's gradients of <G, (T_ab T_bc)[:3]>
    w.r.t. both factors."""
    (R_ab, t_ab), (R_bc, t_bc) = _blocks(T_ab), _blocks(T_bc)
    R, t = pose_compose_np(R_ab, t_ab, R_bc, t_bc)
    T = pose_compose(T_ab, T_bc)
    np.testing.assert_allclose(R, T[:, :3, :3].numpy(), atol=1e-14)
    np.testing.assert_allclose(t, T[:, :3, 3].numpy(), atol=1e-14)
    a, b = T_ab.clone().requires_grad_(True), T_bc.clone().requires_grad_(True)
    ga, gb = torch.autograd.grad((pose_compose(a, b)[:, :3] * G).sum(), (a, b))
    G_R_ab, G_t_ab, G_R_bc, G_t_bc = pose_compose_np_vjp(R_ab, t_ab, R_bc, t_bc, G[:, :, :3].numpy(), G[:, :, 3].numpy())
    for got, want in ((G_R_ab, ga[:, :3, :3]), (G_t_ab, ga[:, :3, 3]), (G_R_bc, gb[:, :3, :3]), (G_t_bc, gb[:, :3, 3])):
        np.testing.assert_allclose(got, want.numpy(), atol=1e-12)
