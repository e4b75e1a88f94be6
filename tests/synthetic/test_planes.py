"""Ray-cast planes: exact planar depth, so back-projected pixels lie on the plane."""

import torch

from docvo.geometry.camera import backproject
from docvo.synthetic.planes import sliding_plane_frames, textured_plane


def test_sliding_plane_frames_depth_lies_on_the_plane():
    """Every pixel of every frame, back-projected with its depth and moved by the camera's pose
    (``x = 0.05 k`` m), satisfies the plane's ``n . X = d`` (unit ``n``); ``T_prev_cur`` is the
    5 cm step along +x."""
    images, depths, K, T = sliding_plane_frames(16, 24, dtype=torch.float64)
    (plane,) = textured_plane(0)
    n, _, _ = plane.axes()
    for k, depth in enumerate(depths):
        assert tuple(images[k].shape) == (1, 3, 16, 24) and (depth > 0).all()
        X = backproject(depth[:, 0], K[None])[0].reshape(-1, 3) + torch.tensor([0.05 * k, 0.0, 0.0], dtype=torch.float64)
        torch.testing.assert_close(X @ n, torch.full((X.shape[0],), plane.offset, dtype=torch.float64))
    expected = torch.eye(4, dtype=torch.float64)
    expected[0, 3] = 0.05
    torch.testing.assert_close(T[0], expected)


def test_sliding_plane_frames_take_the_dtype():
    images, depths, K, T = sliding_plane_frames(dtype=torch.float32)
    assert {x.dtype for x in (*images, *depths, K, T)} == {torch.float32}
    assert tuple(images[0].shape) == (1, 3, 16, 24)
