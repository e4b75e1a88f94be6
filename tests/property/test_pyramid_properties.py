"""The image pyramid (docvo.correction.pyramid): its depth decimation is exact on planes, each level
halves the images and scales K, and bad pyramid settings are rejected."""

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import DEPTH_RATIO, build_pyramid, downsample_depth, downsample_image
from docvo.correction.refine import refine_pair
from docvo.geometry.camera import scale_intrinsics
from docvo.synthetic.planes import default_intrinsics, render_planes, textured_plane


@given(st.integers(0, 100), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(2.0, 8.0))
def test_depth_decimation_is_exact_on_a_plane(seed, tx, ty, distance):
    """On a plane the coarse depth (harmonic mean of 2x2 blocks) equals the plane's ray-cast depth at
    the coarse pixel centres with the half-pixel-scaled K, wherever the block is kept; and the plane
    is kept everywhere its depth varies by less than ``DEPTH_RATIO`` within a block."""
    H, W = 16, 24
    K = default_intrinsics(H, W)
    planes = textured_plane(seed=seed, distance=distance, tilt=(tx, ty))
    _, depth, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
    coarse = downsample_depth(depth[None])[0]
    Kc = scale_intrinsics(K, 0.5, 0.5)
    _, expected, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), Kc, H // 2, W // 2)
    kept = coarse > 0
    assert torch.allclose(coarse[kept], expected[kept], rtol=1e-10)
    blocks = depth[0].reshape(H // 2, 2, W // 2, 2).permute(0, 2, 1, 3).reshape(H // 2, W // 2, 4)
    one_surface = (blocks.min(-1).values > 0) & (blocks.max(-1).values <= DEPTH_RATIO * blocks.min(-1).values)
    assert torch.equal(kept[0], one_surface)


def test_depth_decimation_drops_edges_and_holes():
    """Blocks across a depth edge (ratio above DEPTH_RATIO) or touching an invalid pixel are invalid;
    a one-surface block keeps its harmonic mean."""
    d = torch.tensor([[2.0, 2.0, 2.0, 6.0, 3.0, 0.0], [2.0, 2.0, 2.0, 6.0, 3.0, 3.0]], dtype=torch.float64)[None, None]
    out = downsample_depth(d)[0, 0, 0]
    assert out[0] == 2.0 and out[1] == 0.0 and out[2] == 0.0
    d2 = torch.tensor([[1.0, 1.1], [1.2, 1.0]], dtype=torch.float64)[None, None]
    harmonic = 4 / (1 / 1.0 + 1 / 1.1 + 1 / 1.2 + 1 / 1.0)
    assert torch.isclose(downsample_depth(d2)[0, 0, 0, 0], torch.tensor(harmonic, dtype=torch.float64))


def test_pyramid_levels_halve_images_and_keep_broadcast_batch():
    """Each level halves H and W (odd rows/columns dropped), scales K by the half-pixel rule and
    keeps batch-1 inputs at batch 1."""
    img = torch.rand(1, 3, 35, 50)
    dep = torch.rand(1, 1, 35, 50) + 1
    K = default_intrinsics(35, 50, torch.float32)[None].expand(4, 3, 3)
    lv = build_pyramid((img,), (dep,), (None,), K, 3)
    assert [l.size for l in lv] == [(35, 50), (17, 25), (8, 12)]
    assert lv[2].images[0].shape[0] == 1 and lv[2].explains == (None,)
    assert torch.allclose(lv[1].K, scale_intrinsics(K, 0.5, 0.5))
    assert torch.allclose(lv[1].images[0], downsample_image(img))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"pyramid_levels": 0}, "pyramid_levels"),
        ({"pyramid_levels": 2.0}, "pyramid_levels"),
        ({"pyramid_levels": 2, "pyramid_iterations": (5,)}, "pyramid_iterations"),
        ({"pyramid_levels": 2, "pyramid_iterations": (5, -1)}, "pyramid_iterations"),
    ],
)
def test_bad_pyramid_config_is_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DOCConfig(**kwargs)


def test_too_many_levels_for_the_image_is_rejected(scenes):
    """24 x 64 has room for two levels (12 x 32), not three (6 x 16): the error names the setting."""
    ip, ic, dp, dc, K, T_gt = scenes.pair()
    with pytest.raises(ValueError, match="pyramid_levels=3 makes the coarsest level 6x16"):
        refine_pair(ip, ic, dp, dc, K, T_gt[None], DOCConfig(pyramid_levels=3))


def test_pyramid_iterations_list_becomes_tuple():
    """A list (e.g. from JSON) is accepted and stored as a tuple, so the config stays hashable."""
    cfg = DOCConfig(pyramid_levels=2, pyramid_iterations=[3, 4])
    assert cfg.pyramid_iterations == (3, 4) and cfg.level_iterations == (3, 4)
    hash(cfg)
    assert DOCConfig(pyramid_levels=3, iterations=7).level_iterations == (7, 7, 7)
