"""The paper's values are docvo's defaults, pinned one by one (issue 37: a mutation of DOC+'s
``alpha`` from 0.8 to 0.5 passed the whole suite), and DOC+'s energy at its start is the paper's
weighted sum of its four directional terms at the default configuration (section III-D)."""

from __future__ import annotations

import math

import pytest
import torch

from docvo.correction.config import DEFAULT_LR, DOCConfig
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_inverse
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

H, W = 32, 96
XI_GT = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.4], dtype=torch.float64)
NOISE = torch.tensor([[0.01, -0.01, 0.005, 0.03, -0.02, 0.02]], dtype=torch.float64)


@pytest.mark.parametrize(
    "field, paper",
    [
        ("iterations", 20),  # III-C: 20 Adam iterations a frame
        ("alpha", 0.8),  # III-D: weight of the consecutive pair in DOC+
        ("prev_lr_scale", 0.1),  # III-D: the previous pose moves at a 10x smaller rate
        ("d_max", 5.0),  # III-B: occlusion test only for points nearer than d_m = 5 m
        ("optimizer", "adam"),
        ("robust", "truncation"),  # III-B: truncated L1
        ("occlusion_mask", True),
        ("explainability_mask", True),
        ("pyramid_levels", 1),
    ],
)
def test_docconfig_defaults_are_the_papers(field, paper):
    """Property: each default of DOCConfig is the paper's value, compared with the literal (a
    changed default fails here by name, whatever else still passes)."""
    assert getattr(DOCConfig(), field) == paper


def test_default_rate_is_the_studied_one():
    """Property: the default Adam rate is 5e-3, the rate the lr study chose on its tuning seeds
    (100-107) and judged non-inferior to every rate of its grid on the confirmatory seeds."""
    assert DEFAULT_LR == 5e-3 and DOCConfig().lr == DEFAULT_LR and DOCConfig().lr_translation is None


def _frames() -> tuple[list[torch.Tensor], list[torch.Tensor], torch.Tensor, list[torch.Tensor]]:
    K = default_intrinsics(H, W)
    planes = two_planes(seed=4, near=2.0, far=5.0)
    poses = [pose_exp(XI_GT * i) for i in range(3)]
    rendered = [render_planes(planes, T, K, H, W) for T in poses]
    images = [r[0][None].double() for r in rendered]
    depths = [r[1][None].double() for r in rendered]
    rel = [pose_inverse(a) @ b for a, b in zip(poses, poses[1:])]
    return images, depths, K.double(), rel


@pytest.mark.parametrize("backend", ["autograd", "fused"])
def test_doc_plus_starting_energy_weights_its_pairs_by_alpha(backend):
    """Property: at the default configuration DOC+'s energy at its start is
    ``0.8 (E_{i-1}^i + E_i^{i-1}) + 0.2 (E_{i-2}^i + E_i^{i-2})``, each pair's forward and backward
    terms being DOC's energy of that pair at the same poses (T_{i-2<-i} = T_{i-2<-i-1} T_{i-1<-i});
    a wrong alpha (0.5) or swapped weights would not give it."""
    (i0, i1, i2), (d0, d1, d2), K, (T10, T21) = _frames()
    T_prev, T_cur = (pose_exp(NOISE) @ T10)[0:1], (pose_exp(-NOISE) @ T21)[0:1]
    cfg = DOCConfig(backend=backend)
    plus = refine_triplet(i0, i1, i2, d0, d1, d2, K, T_prev, T_cur, cfg)
    consecutive = refine_pair(i1, i2, d1, d2, K, T_cur, cfg).loss_initial
    skipping = refine_pair(i0, i2, d0, d2, K, T_prev @ T_cur, cfg).loss_initial
    expected = 0.8 * consecutive + 0.2 * skipping
    assert torch.allclose(plus.loss_initial, expected, rtol=1e-9, atol=0), (plus.loss_initial, consecutive, skipping)
    wrong = 0.5 * consecutive + 0.5 * skipping
    assert not math.isclose(float(plus.loss_initial), float(wrong), rel_tol=1e-6)

