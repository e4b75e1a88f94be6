"""Photometric nuisances applied to rendered images: exposure/brightness change, sensor noise,
and per-frame lighting change for the lit shading modes. All seeded."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.scenes.base import DirectionalLight
from sim.trajectories import rotation_xyz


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
        for name in ("exposure_std", "brightness_std", "noise_std", "light_intensity_std"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")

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
