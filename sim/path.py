"""A smooth planar path (world xy, z up), parametrised by arc length: roads and driving."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Path2D:
    """Densely sampled path.

    Attributes:
        s: (N,) arc length in metres, increasing from 0.
        xy: (N, 2) points in world metres.
        heading: (N,) direction of travel in radians from +x (unwrapped).
    """

    s: np.ndarray
    xy: np.ndarray
    heading: np.ndarray

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @classmethod
    def from_curvature(cls, length: float, curvature: np.ndarray | float = 0.0, ds: float = 0.25,
                       start_xy: tuple[float, float] = (0.0, 0.0), start_heading: float = 0.0) -> "Path2D":
        """Integrate a curvature profile (1/m, scalar or sampled at every ``ds``) along ``length``."""
        if length <= 0 or ds <= 0:
            raise ValueError("length and ds must be positive")
        n = int(np.ceil(length / ds)) + 1
        s = np.arange(n) * ds
        kappa = np.broadcast_to(np.asarray(curvature, dtype=np.float64), (n,))
        heading = start_heading + np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)])
        mid = 0.5 * (heading[1:] + heading[:-1])
        steps = np.stack([np.cos(mid), np.sin(mid)], axis=1) * ds
        xy = np.asarray(start_xy, dtype=np.float64) + np.concatenate([[[0.0, 0.0]], np.cumsum(steps, 0)])
        return cls(s, xy, heading)

    def at(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Points (..., 2) and headings (...) at arc lengths ``s`` (linear interpolation)."""
        s = np.asarray(s, dtype=np.float64)
        if np.any(s < -1e-9) or np.any(s > self.length + 1e-9):
            raise ValueError(f"arc length outside [0, {self.length:.1f}] m")
        x = np.interp(s, self.s, self.xy[:, 0])
        y = np.interp(s, self.s, self.xy[:, 1])
        return np.stack([x, y], axis=-1), np.interp(s, self.s, self.heading)

    def frame(self, s: np.ndarray | float, lateral: float = 0.0, z: float = 0.0) -> np.ndarray:
        """Poses (..., 4, 4) of a frame riding the path: x forward, y left, z up, at ``lateral``
        metres to the left of the path and height ``z``."""
        xy, h = self.at(s)
        c, sn = np.cos(h), np.sin(h)
        T = np.zeros(np.shape(h) + (4, 4))
        T[..., 0, 0], T[..., 1, 0] = c, sn
        T[..., 0, 1], T[..., 1, 1] = -sn, c
        T[..., 2, 2] = 1.0
        T[..., 0, 3] = xy[..., 0] - sn * lateral
        T[..., 1, 3] = xy[..., 1] + c * lateral
        T[..., 2, 3] = z
        T[..., 3, 3] = 1.0
        return T
