"""Photometric nuisances applied to rendered images: exposure/brightness change, sensor noise,
and per-frame lighting change for the lit shading modes. All seeded."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.scenes.base import DirectionalLight
from sim.trajectories import rotation_xyz


#: Largest accepted value of each nuisance: past it most frames are saturated or drowned (every
#: image black, white or noise), which no study of the correction can use.
NUISANCE_MAX = {"exposure_std": 1.0, "brightness_std": 0.5, "noise_std": 0.5, "light_intensity_std": 1.0}
NUISANCE_WHY = {
    "exposure_std": "a log-gain std of 1 already scales a frame by e in either direction at one sigma",
    "brightness_std": "the image spans [0, 1]: a bias of 0.5 at one sigma saturates half the frames",
    "noise_std": "per-pixel noise of 0.5 on a [0, 1] image leaves no texture",
    "light_intensity_std": "a relative std of 1 switches the lights off at one sigma",
}


@dataclass(frozen=True)
class Nuisance:
    """Per-frame photometric nuisance settings (all 0 = none).

    Attributes:
        exposure_std: std of the per-frame log gain (image = gain * image + bias).
        brightness_std: std of the per-frame additive bias (image units, [0, 1] scale).
        noise_std: std of i.i.d. Gaussian sensor noise per pixel and channel (image units).
        light_intensity_std: relative std of the per-frame light intensity (lit shading only).
        light_azimuth_deg_per_frame: the lights turn about the world z axis by this much per frame
            (lit shading only).
    """

    exposure_std: float = 0.0
    brightness_std: float = 0.0
    noise_std: float = 0.0
    light_intensity_std: float = 0.0
    light_azimuth_deg_per_frame: float = 0.0

    def __post_init__(self) -> None:
        for name, top in NUISANCE_MAX.items():
            v = getattr(self, name)
            if not 0 <= v <= top:  # also refuses NaN
                raise ValueError(f"{name} must be a number in [0, {top:g}], got {v!r} ({NUISANCE_WHY[name]})")
        v = self.light_azimuth_deg_per_frame
        if not abs(v) <= 180:
            raise ValueError(f"light_azimuth_deg_per_frame must be a number in [-180, 180], got {v!r}")

    @property
    def changes_lighting(self) -> bool:
        return self.light_intensity_std > 0 or self.light_azimuth_deg_per_frame != 0

    def exposure(self, seed: int, frame: int) -> tuple[float, float]:
        """(gain, bias) of a frame; shared by both stereo cameras."""
        rng = np.random.default_rng([seed, frame, 1])
        return float(np.exp(self.exposure_std * rng.standard_normal())), float(self.brightness_std * rng.standard_normal())

    def apply(self, rgb: np.ndarray, seed: int, frame: int, camera: int) -> np.ndarray:
        """uint8 (H, W, 3) -> uint8 (H, W, 3) with exposure and noise (identity when all 0)."""
        if self.exposure_std == 0 and self.brightness_std == 0 and self.noise_std == 0:
            return rgb
        gain, bias = self.exposure(seed, frame)
        img = rgb.astype(np.float64) / 255.0 * gain + bias
        if self.noise_std > 0:
            img += self.noise_std * np.random.default_rng([seed, frame, 2, camera]).standard_normal(img.shape)
        return np.round(np.clip(img, 0.0, 1.0) * 255.0).astype(np.uint8)

    def lights(self, base: list[DirectionalLight], seed: int, frame: int) -> list[DirectionalLight]:
        """The scene's lights changed for one frame."""
        rng = np.random.default_rng([seed, frame, 3])
        R = rotation_xyz(0.0, 0.0, np.deg2rad(self.light_azimuth_deg_per_frame * frame))
        out = []
        for light in base:
            gain = max(0.0, 1.0 + self.light_intensity_std * rng.standard_normal())
            out.append(DirectionalLight(tuple(R @ np.asarray(light.direction, float)),
                                        light.intensity * gain, light.color))
        return out
