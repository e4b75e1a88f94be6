"""In-memory stereo sequences ray-cast from ``docvo.synthetic.planes`` planes (no renderer needed).

A street-like corridor: ground plane 1.5 m below the camera, walls 2.5 m to either side, an end
wall 25 m ahead, all textured; a stereo rig with the right camera at ``+x`` and a camera moving
forward with a slight yaw.  Frames follow the ``sim.io.Sequence`` interface (numpy, ``(H, W, 3)``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from docvo.geometry.se3 import pose_exp
from docvo.synthetic.planes import Plane, Texture, default_intrinsics, render_planes
from docvo.training.config import TrainConfig, sized, tiny


def corridor(seed: int = 0) -> list[Plane]:
    """Ground, two walls and an end wall (OpenCV world frame: y down, z forward)."""
    return [
        Plane(normal=(0.0, -1.0, 0.0), offset=-1.5, texture=Texture.random(seed, min_wavelength=0.3, max_wavelength=3.0)),
        Plane(normal=(1.0, 0.0, 0.0), offset=-2.5, texture=Texture.random(seed + 1, min_wavelength=0.3, max_wavelength=3.0)),
        Plane(normal=(1.0, 0.0, 0.0), offset=2.5, texture=Texture.random(seed + 2, min_wavelength=0.3, max_wavelength=3.0)),
        Plane(normal=(0.0, 0.0, 1.0), offset=25.0, texture=Texture.random(seed + 3, min_wavelength=0.3, max_wavelength=3.0)),
    ]


class AnalyticSequence:
    """A rendered-on-demand stereo sequence with exact depth and poses (the ``Sequence`` interface)."""

    def __init__(self, n: int = 6, H: int = 32, W: int = 96, baseline: float = 0.5, step: float = 0.4, seed: int = 0) -> None:
        self.planes = corridor(seed)
        self.H, self.W = H, W
        self._K = default_intrinsics(H, W)
        self.K = self._K.numpy()
        self.size = (W, H)
        self.baseline = baseline
        xi = torch.zeros(n, 6, dtype=torch.float64)
        xi[:, 1] = 0.01 * torch.arange(n)  # slow yaw
        xi[:, 5] = step * torch.arange(n)  # forward
        xi[:, 3] = 0.1 * torch.sin(torch.arange(n, dtype=torch.float64))
        self._poses = pose_exp(xi)
        self._poses = torch.linalg.inv(self._poses[0]) @ self._poses  # first pose identity
        self._T_left_right = torch.eye(4, dtype=torch.float64)
        self._T_left_right[0, 3] = baseline
        self._cache: dict[tuple[int, bool], tuple[np.ndarray, np.ndarray]] = {}

    def __len__(self) -> int:
        return self._poses.shape[0]

    @property
    def poses(self) -> np.ndarray:
        return self._poses.numpy()

    def _render(self, i: int, right: bool) -> tuple[np.ndarray, np.ndarray]:
        if (i, right) not in self._cache:
            T = self._poses[i] @ self._T_left_right if right else self._poses[i]
            img, depth, _ = render_planes(self.planes, T, self._K, self.H, self.W)
            self._cache[(i, right)] = (img.permute(1, 2, 0).float().numpy(), depth[0].float().numpy())
        return self._cache[(i, right)]

    def image(self, i: int) -> np.ndarray:
        return self._render(i, False)[0]

    def image_right(self, i: int) -> np.ndarray:
        return self._render(i, True)[0]

    def depth(self, i: int) -> np.ndarray:
        return self._render(i, False)[1]


def make_config(steps: int = 40, **overrides) -> TrainConfig:
    """The tiny preset at 32x96 (stride 16), logging every step, for fast CPU tests."""
    cfg = sized(tiny(), 32, 96)
    return replace(cfg, steps=steps, batch_size=2, lr=1e-3, log_every=1, checkpoint_every=0, val_every=0, num_threads=1,
                   **overrides)
