"""An in-memory stereo sequence of ray-cast textured planes (no renderer): a short, walled corridor.

What the training code needs from a sequence, exact and renderer-free, for tests and examples of
:mod:`docvo.training`: left and right images, planar depth of the left camera and camera-to-world
poses ``T_w_c``.  Frames are ray-cast with :func:`docvo.synthetic.planes.render_planes` on first
access and cached.

World frame: the OpenCV camera frame of the first left camera (x right, y down, z forward).  The
scene: a ground plane 1.5 m below the camera, walls 2.5 m to either side and an end wall 25 m
ahead, all textured.  The camera moves ``step`` metres a frame along +z with a slow yaw (0.01 rad a
frame, as an exponential coordinate) and a sideways sway ``0.1 sin(i)`` m; the first pose is the
identity.  The stereo partner sits ``baseline`` metres along +x of the left camera
(``T_left_right`` = translation ``(baseline, 0, 0)``).  Images are ``(H, W, 3)`` float32 in [0, 1],
depth ``(H, W)`` float32 metres (0 = no geometry).
"""

from __future__ import annotations

import numpy as np
import torch

from docvo.geometry.se3 import pose_exp
from docvo.synthetic.planes import Plane, Texture, default_intrinsics, render_planes


def stereo_corridor_planes(seed: int = 0) -> list[Plane]:
    """Ground, two side walls and an end wall, each with a seeded texture (wavelengths 0.3 .. 3 m)."""
    return [
        Plane(normal=(0.0, -1.0, 0.0), offset=-1.5, texture=Texture.random(seed, min_wavelength=0.3, max_wavelength=3.0)),
        Plane(normal=(1.0, 0.0, 0.0), offset=-2.5, texture=Texture.random(seed + 1, min_wavelength=0.3, max_wavelength=3.0)),
        Plane(normal=(1.0, 0.0, 0.0), offset=2.5, texture=Texture.random(seed + 2, min_wavelength=0.3, max_wavelength=3.0)),
        Plane(normal=(0.0, 0.0, 1.0), offset=25.0, texture=Texture.random(seed + 3, min_wavelength=0.3, max_wavelength=3.0)),
    ]


class StereoCorridor:
    """``n`` stereo frames of the corridor at ``W x H`` pixels, with exact depth and poses.

    Attributes:
        K: ``(3, 3)`` float64 intrinsics (:func:`docvo.synthetic.planes.default_intrinsics`).
        size: ``(W, H)``.
        baseline: stereo baseline in metres (right camera at +x).
    """

    def __init__(self, n: int = 6, H: int = 32, W: int = 96, baseline: float = 0.5, step: float = 0.4, seed: int = 0) -> None:
        self.planes = stereo_corridor_planes(seed)
        self.H, self.W = H, W
        self._K = default_intrinsics(H, W)
        self.K = self._K.numpy()
        self.size = (W, H)
        self.baseline = baseline
        xi = torch.zeros(n, 6, dtype=torch.float64)
        xi[:, 1] = 0.01 * torch.arange(n)  # slow yaw
        xi[:, 5] = step * torch.arange(n)  # forward
        xi[:, 3] = 0.1 * torch.sin(torch.arange(n, dtype=torch.float64))
        poses = pose_exp(xi)
        self._poses = torch.linalg.inv(poses[0]) @ poses  # first pose identity
        self._T_left_right = torch.eye(4, dtype=torch.float64)
        self._T_left_right[0, 3] = baseline
        self._cache: dict[tuple[int, bool], tuple[np.ndarray, np.ndarray]] = {}

    def __len__(self) -> int:
        return self._poses.shape[0]

    @property
    def poses(self) -> np.ndarray:
        """``T_w_c (n, 4, 4)`` of the left camera."""
        return self._poses.numpy()

    def _render(self, i: int, right: bool) -> tuple[np.ndarray, np.ndarray]:
        if (i, right) not in self._cache:
            T = self._poses[i] @ self._T_left_right if right else self._poses[i]
            img, depth, _ = render_planes(self.planes, T, self._K, self.H, self.W)
            self._cache[(i, right)] = (img.permute(1, 2, 0).float().numpy(), depth[0].float().numpy())
        return self._cache[(i, right)]

    def image(self, i: int) -> np.ndarray:
        """Left image ``(H, W, 3)`` of frame ``i``."""
        return self._render(i, False)[0]

    def image_right(self, i: int) -> np.ndarray:
        """Right image ``(H, W, 3)`` of frame ``i``."""
        return self._render(i, True)[0]

    def depth(self, i: int) -> np.ndarray:
        """Planar depth ``(H, W)`` of the left camera at frame ``i``."""
        return self._render(i, False)[1]
