"""sim.nuisance: photometric nuisances that change nothing when zero, are seeded per (seed, frame),
share a frame's exposure between the stereo cameras while their noise differs, and refuse values that
leave no usable image, saying why."""

from __future__ import annotations

import numpy as np
import pytest

from sim.nuisance import NUISANCE_MAX, Nuisance
from sim.scenes.base import DirectionalLight

RGB = np.random.default_rng(0).integers(30, 220, size=(8, 12, 3), dtype=np.uint8)


def test_no_nuisance_is_the_identity():
    """All zero: the image is returned as given and the lighting does not change."""
    n = Nuisance()
    assert n.apply(RGB, seed=0, frame=3, camera=0) is RGB and not n.changes_lighting


def test_nuisances_are_seeded_per_frame_and_exposure_is_shared_by_both_cameras():
    """Same (seed, frame, camera): same image; another frame differs; the exposure (gain, bias) is one
    per frame for both cameras, the sensor noise is each camera's own."""
    exposure = Nuisance(exposure_std=0.2, brightness_std=0.05)
    a = exposure.apply(RGB, seed=1, frame=2, camera=0)
    assert a.dtype == np.uint8 and a.shape == RGB.shape
    assert np.array_equal(a, exposure.apply(RGB, seed=1, frame=2, camera=0))
    assert np.array_equal(a, exposure.apply(RGB, seed=1, frame=2, camera=1))
    assert not np.array_equal(a, exposure.apply(RGB, seed=1, frame=3, camera=0))
    noise = Nuisance(noise_std=0.05)
    assert not np.array_equal(noise.apply(RGB, 1, 2, 0), noise.apply(RGB, 1, 2, 1))


def test_lights_turn_by_the_azimuth_per_frame():
    """Frame ``k`` turns the lights ``k`` times the azimuth about world z, keeping their intensity
    when it has no std."""
    light = DirectionalLight((1.0, 0.0, -1.0), 2.0, (1.0, 1.0, 1.0))
    (turned,) = Nuisance(light_azimuth_deg_per_frame=30.0).lights([light], seed=0, frame=3)
    assert np.allclose(turned.direction, (0.0, 1.0, -1.0), atol=1e-12) and turned.intensity == 2.0


@pytest.mark.parametrize("name", sorted(NUISANCE_MAX))
def test_values_past_the_maximum_or_nan_are_refused_with_the_reason(name):
    """Past :data:`NUISANCE_MAX`, negative or NaN: a ValueError naming the field and its range."""
    for bad in (NUISANCE_MAX[name] * 1.01, -0.1, float("nan")):
        with pytest.raises(ValueError, match=f"{name} must be a number in"):
            Nuisance(**{name: bad})
