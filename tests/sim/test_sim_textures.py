"""sim.textures: seeded, tileable RGB textures (uint8, (S, S, 3)) and user images read as textures,
with a missing or undecodable file refused by name."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sim import textures

PROCEDURAL = ("noise_texture", "asphalt", "checker", "bricks", "foliage", "facade", "planks")


@pytest.mark.parametrize("name", PROCEDURAL)
def test_procedural_textures_are_seeded_rgb_uint8(name):
    """``(S, S, 3)`` uint8 with texture (not one colour); one seed one image, another seed another."""
    make = getattr(textures, name)
    a = make(32, 1)
    assert a.shape == (32, 32, 3) and a.dtype == np.uint8 and a.std() > 1
    assert np.array_equal(a, make(32, 1)) and not np.array_equal(a, make(32, 2))


def test_fractal_noise_is_normalised_and_tiles():
    """Zero mean, unit std, and periodic: the step across the wrap-around edge is like any other step."""
    x = textures.fractal_noise(64, 3)
    assert abs(x.mean()) < 1e-12 and x.std() == pytest.approx(1.0)
    inner = np.abs(np.diff(x, axis=0)).mean()
    assert np.abs(x[0] - x[-1]).mean() < 2 * inner and np.abs(x[:, 0] - x[:, -1]).mean() < 2 * np.abs(np.diff(x, axis=1)).mean()


def test_image_texture_reads_rgb_and_resizes(tmp_path):
    """A PNG is read as RGB (not OpenCV's BGR) and resized to (size, size) when asked."""
    rgb = np.zeros((8, 16, 3), np.uint8)
    rgb[..., 0] = 200  # red
    cv2.imwrite(str(tmp_path / "t.png"), rgb[..., ::-1])
    assert np.array_equal(textures.image_texture(tmp_path / "t.png"), rgb)
    small = textures.image_texture(tmp_path / "t.png", size=4)
    assert small.shape == (4, 4, 3) and (small[..., 0] == 200).all()


def test_missing_or_unreadable_images_are_refused(tmp_path):
    """A missing file and one that is no image are refused naming the path."""
    (tmp_path / "bad.png").write_bytes(b"not an image")
    for path in (tmp_path / "missing.png", tmp_path / "bad.png"):
        with pytest.raises(FileNotFoundError, match="missing or not a readable image"):
            textures.image_texture(path)
