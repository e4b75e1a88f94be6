"""Properties of back-projection, projection and the scaling of intrinsics (docvo.geometry.camera)."""


import numpy as np
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.geometry.camera import backproject, project, scale_intrinsics
from docvo.testing import strategies as sd

H, W = 12, 16


@given(sd.intrinsics(H, W), sd.depth_maps(H, W, min_depth=0.1, max_depth=100.0))
def test_backproject_then_project_is_identity(K, depth):
    """project(K backproject(D, K)) returns every pixel centre, and z = (K X)_2 equals the depth."""
    pts = backproject(depth, K[None])  # (1, H, W, 3)
    p = K[None] @ pts.reshape(1, -1, 3).transpose(1, 2)  # (1, 3, H W)
    uv = project(p, eps=1e-6).reshape(1, 2, H, W)
    v, u = torch.meshgrid(torch.arange(H, dtype=torch.float64), torch.arange(W, dtype=torch.float64), indexing="ij")
    assert torch.allclose(uv[0, 0], u, atol=1e-9) and torch.allclose(uv[0, 1], v, atol=1e-9)
    assert torch.allclose(p[0, 2].reshape(H, W), depth, rtol=1e-12)


@given(st.integers(8, 64), st.integers(8, 64), st.integers(4, 256), st.integers(4, 256))
def test_scale_intrinsics_maps_image_edges_to_edges(H0, W0, H1, W1):
    """The half-pixel rule: the outer edges -0.5 and W-0.5 of the old image map to those of the new."""
    K = torch.tensor([[50.0, 0, (W0 - 1) / 2 + 1.3], [0, 40.0, (H0 - 1) / 2 - 0.7], [0, 0, 1]], dtype=torch.float64)
    K1 = scale_intrinsics(K, W1 / W0, H1 / H0)
    X = torch.tensor([0.3, -0.2, 2.0], dtype=torch.float64)
    p0 = K @ X / X[2]
    p1 = K1 @ X / X[2]
    assert torch.allclose(p1[0], (p0[0] + 0.5) * W1 / W0 - 0.5) and torch.allclose(p1[1], (p0[1] + 0.5) * H1 / H0 - 0.5)
    # Image edges: u = -0.5 -> -0.5 and u = W0 - 0.5 -> W1 - 0.5.
    S = K1 @ torch.linalg.inv(K)
    for u, expected in ((-0.5, -0.5), (W0 - 0.5, W1 - 0.5)):
        assert abs((S @ torch.tensor([u, 0.0, 1.0], dtype=torch.float64))[0].item() - expected) < 1e-9


def test_scale_intrinsics_agrees_with_cv2_resize():
    """A bright pixel at an analytic position moves where scale_intrinsics predicts after cv2.resize."""
    import cv2

    img = np.zeros((40, 60), np.float32)
    img[10:14, 20:24] = 1.0  # centroid at (21.5, 11.5)
    small = cv2.resize(img, (30, 20), interpolation=cv2.INTER_AREA)
    v, u = np.nonzero(small > 0)
    w = small[v, u]
    cu, cv = (u * w).sum() / w.sum(), (v * w).sum() / w.sum()
    S = scale_intrinsics(torch.eye(3, dtype=torch.float64), 0.5, 0.5)
    pred = S @ torch.tensor([21.5, 11.5, 1.0], dtype=torch.float64)
    assert abs(cu - pred[0].item()) < 1e-6 and abs(cv - pred[1].item()) < 1e-6
