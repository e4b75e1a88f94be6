"""Rendered problems for method tests (docvo.testing.rendered): a rendered sequence cached on disk
under the directory ``DOCVO_RENDER_CACHE`` names, read back identical by a later call (rendered
scenes: needs GL)."""

import numpy as np
import pytest

from docvo.testing.rendered import CACHE_ENV, cache_dir, rendered_sequence


def test_cache_dir_is_the_environments(tmp_path, monkeypatch):
    """``DOCVO_RENDER_CACHE`` names the cache directory when set."""
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    assert cache_dir() == tmp_path


@pytest.mark.gl
def test_a_rendered_sequence_is_stored_once_and_read_back_identical(tmp_path, monkeypatch):
    """The first call renders and writes one file into the cache; a later call (another process's, here
    with the in-memory cache cleared) reads it: same images, depths, masks, K and poses."""
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    rendered_sequence.cache_clear()
    first = rendered_sequence("plane", 0, frames=3, size=(32, 16))
    (stored,) = tmp_path.glob("plane-seed0-3f-32x16-*.npz")
    rendered_sequence.cache_clear()
    again = rendered_sequence("plane", 0, frames=3, size=(32, 16))
    rendered_sequence.cache_clear()
    assert len(again) == 3 and again.size == (32, 16) and list(tmp_path.iterdir()) == [stored]
    img = again.image(2)
    assert img.shape == (16, 32, 3) and img.dtype == np.float32 and 0 <= img.min() and img.max() <= 1
    assert np.array_equal(img, first.image(2)) and np.array_equal(again.depth(1), first.depth(1))
    assert np.array_equal(again.explainable_mask(0), first.explainable_mask(0))
    assert np.array_equal(again.K, first.K) and np.array_equal(again.poses, first.poses)
