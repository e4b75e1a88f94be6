"""camera.project: the perspective division with a floor on z, which keeps points behind the camera finite."""

import torch

from docvo.geometry.camera import project


def test_project_divides_by_z_and_floors_it():
    """uv = p_{:2} / max(p_2, eps): exact for z > eps, finite (divided by eps) for z <= eps."""
    p = torch.tensor([[[2.0, 3.0, -1.0, 0.0], [4.0, -6.0, 1.0, 5.0], [2.0, 0.5, -3.0, 0.0]]], dtype=torch.float64)
    uv = project(p, eps=1e-3)
    expected = torch.tensor([[[1.0, 6.0, -1e3, 0.0], [2.0, -12.0, 1e3, 5e3]]], dtype=torch.float64)
    assert uv.shape == (1, 2, 4) and torch.equal(uv, expected)
