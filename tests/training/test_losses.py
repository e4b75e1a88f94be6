"""The self-supervised losses (docvo.training.losses): the per-pixel minimum over sources and the explainability regulariser."""

from __future__ import annotations

import pytest
import torch

from docvo.training.losses import explainability_regulariser, min_reprojection_error


def test_min_reprojection_ignores_invalid_sources() -> None:
    target = torch.rand(1, 3, 8, 8)
    depth = torch.full((1, 1, 8, 8), 2.0)
    K = torch.tensor([[8.0, 0, 3.5], [0, 8.0, 3.5], [0, 0, 1]])[None]
    eye = torch.eye(4)[None]
    far = eye.clone()
    far[0, 0, 3] = 100.0  # everything lands outside the image
    err, valid = min_reprojection_error(target, [(torch.rand(1, 3, 8, 8), far, torch.tensor([True])),
                                                 (target, eye, torch.tensor([True]))], depth, K, 0.85)
    assert valid.all() and err.abs().max() < 1e-5  # the identity source wins everywhere
    err, valid = min_reprojection_error(target, [(target, eye, torch.tensor([False]))], depth, K, 0.85)
    assert not valid.any() and (err == 0).all()


def test_explainability_regulariser_pulls_towards_one() -> None:
    assert explainability_regulariser(torch.ones(1, 1, 4, 4)) == pytest.approx(0.0, abs=1e-6)
    assert explainability_regulariser(torch.full((1, 1, 4, 4), 0.5)) == pytest.approx(0.6931, abs=1e-4)
