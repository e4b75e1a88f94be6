"""An in-memory sequence of ray-cast textured planes (no renderer): a "street" corridor.

It implements the ``Sequence`` interface of ``docs/INTERFACES.md`` (the subset the pipeline uses
plus the optional ground truth it lacks, which is ``None``), so the pipeline, its tests and the demo
run without OpenGL.  Frames are rendered on first access with :func:`docvo.synthetic.planes.render_planes`
and cached.

World frame: the OpenCV camera frame of a camera at the identity (x right, y down, z forward).
The corridor: a ground plane ``camera_height`` metres below the camera and two facades at
``x = +-half_width``; the camera drives along +z about ``speed`` metres a frame, weaving laterally
with a heading that follows the weave, plus small pitch and roll oscillations.  Pixels whose depth
exceeds ``max_depth`` are "sky": depth 0 and a constant grey, like the background of a rendered
scene.  Images are supersampled (``supersample**2`` rays a pixel, area-averaged) against aliasing
of the far texture.  Depth is ``1 / mean(1 / z)`` of the sub-pixel rays, which is the exact planar
depth at the pixel centre when they all hit one plane (``1/z`` is affine in ``(u, v)`` on a plane);
a pixel is valid only if all of its rays hit geometry.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from docvo.synthetic.planes import Plane, Texture, default_intrinsics, render_planes


def corridor_planes(seed: int = 0, half_width: float = 5.0, camera_height: float = 1.6) -> list[Plane]:
    """Ground plane (``y = camera_height``) and facades at ``x = -half_width`` and ``x = +half_width``."""
    return [
        Plane(normal=(0.0, 1.0, 0.0), offset=camera_height, texture=Texture.random(seed, n=12, min_wavelength=0.25, max_wavelength=2.5)),
        Plane(normal=(1.0, 0.0, 0.0), offset=-half_width, texture=Texture.random(seed + 1, n=12, min_wavelength=0.4, max_wavelength=4.0)),
        Plane(normal=(1.0, 0.0, 0.0), offset=half_width, texture=Texture.random(seed + 2, n=12, min_wavelength=0.4, max_wavelength=4.0)),
    ]


def _rotation(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``R = R_y(yaw) R_x(pitch) R_z(roll)`` in the OpenCV frame (y down: yaw about y)."""
    cy, sy, cp, sp, cr, sr = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    Rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    return Ry @ Rx @ Rz


def corridor_trajectory(
    n_frames: int,
    seed: int = 0,
    speed: float = 1.0,
    weave_amplitude: float = 1.0,
    weave_period: float = 60.0,
    tilt_deg: float = 0.5,
) -> np.ndarray:
    """Camera-to-world poses ``T_w_c (n_frames, 4, 4)`` driving along +z (see the module docstring).

    The speed varies smoothly by +-10 %; lateral position ``x = A sin(2 pi z / period + phase)``
    with the heading along the path tangent; pitch and roll oscillate within ``+-tilt_deg``.
    """
    if n_frames < 1:
        raise ValueError(f"n_frames must be >= 1, got {n_frames}")
    rng = np.random.default_rng(seed)
    phase, p_pitch, p_roll, p_speed = rng.uniform(0, 2 * np.pi, 4)
    k = np.arange(n_frames)
    steps = speed * (1 + 0.1 * np.sin(2 * np.pi * k / 40.0 + p_speed))
    z = np.concatenate([[0.0], np.cumsum(steps[:-1])])
    w = 2 * np.pi / weave_period
    x = weave_amplitude * (np.sin(w * z + phase) - np.sin(phase))
    yaw = np.arctan(weave_amplitude * w * np.cos(w * z + phase))
    tilt = np.deg2rad(tilt_deg)
    poses = np.tile(np.eye(4), (n_frames, 1, 1))
    for i in range(n_frames):
        poses[i, :3, :3] = _rotation(yaw[i], tilt * math.sin(2 * np.pi * i / 35.0 + p_pitch), tilt * math.sin(2 * np.pi * i / 50.0 + p_roll))
        poses[i, :3, 3] = (x[i], 0.0, z[i])
    return poses


class AnalyticSequence:
    """Ray-cast sequence with exact depth and poses, implementing the ``Sequence`` interface.

    Args:
        planes: the scene (:mod:`docvo.synthetic.planes`).
        poses: ``(N, 4, 4)`` camera-to-world ``T_w_c``.
        size: ``(W, H)`` in pixels; ``K`` defaults to :func:`default_intrinsics`.
        max_depth: beyond this planar depth (m) a pixel is sky (depth 0, colour ``sky``).
        supersample: rays per pixel along each axis (area-averaged colour).
        meta: extra metadata merged into ``meta``.
    """

    def __init__(
        self,
        planes: list[Plane],
        poses: np.ndarray,
        size: tuple[int, int],
        K: np.ndarray | None = None,
        max_depth: float = 40.0,
        sky: float = 0.7,
        supersample: int = 2,
        meta: dict[str, Any] | None = None,
    ) -> None:
        W, H = size
        self.size = (int(W), int(H))
        self.K = np.asarray(default_intrinsics(H, W).numpy() if K is None else K, dtype=np.float64)
        self.poses = np.asarray(poses, dtype=np.float64)
        self.baseline = None
        self._planes, self._max_depth, self._sky, self._ss = planes, float(max_depth), float(sky), int(supersample)
        self.meta = {"source": "docvo.synthetic.corridor", "size": list(self.size), "max_depth": max_depth,
                     "supersample": supersample, **(meta or {})}
        self._cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def __len__(self) -> int:
        return len(self.poses)

    def _render(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        if not 0 <= i < len(self):
            raise IndexError(f"frame {i} out of range for a sequence of {len(self)} frames")
        if i not in self._cache:
            W, H = self.size
            s = self._ss
            # Supersampled intrinsics: pixel (u, v) covers sub-pixels s u .. s u + s - 1.
            K_ss = torch.from_numpy(self.K).clone()
            K_ss[:2, :2] *= s
            K_ss[:2, 2] = (K_ss[:2, 2] + 0.5) * s - 0.5
            img, depth, _ = render_planes(self._planes, torch.from_numpy(self.poses[i]), K_ss, H * s, W * s)
            sky = (depth <= 0) | (depth > self._max_depth)
            img = torch.where(sky, torch.full_like(img, self._sky), img)
            depth = torch.where(sky, torch.zeros_like(depth), depth)
            img = F.avg_pool2d(img[None], s)[0]
            all_hit = F.avg_pool2d((~sky).to(depth.dtype)[None], s)[0] == 1
            inv = F.avg_pool2d(torch.where(sky, torch.zeros_like(depth), 1 / depth.clamp_min(1e-9))[None], s)[0]
            depth = torch.where(all_hit, 1 / inv.clamp_min(1e-9), torch.zeros_like(inv))
            self._cache[i] = (
                img.permute(1, 2, 0).numpy().astype(np.float32),
                depth[0].numpy().astype(np.float32),
            )
        return self._cache[i]

    def image(self, i: int) -> np.ndarray:
        """``(H, W, 3)`` float32 RGB in [0, 1]."""
        return self._render(i)[0]

    def depth(self, i: int) -> np.ndarray:
        """``(H, W)`` float32 planar depth (m), 0 = sky."""
        return self._render(i)[1]

    def image_right(self, i: int) -> None:
        return None

    def dynamic_mask(self, i: int) -> None:
        return None

    def explainable_mask(self, i: int) -> None:
        """None: every pixel of this static, unlit scene is explainable."""
        return None

    def occlusion(self, i: int) -> None:
        return None

    def flow(self, i: int) -> None:
        return None


def corridor_sequence(
    n_frames: int = 20, size: tuple[int, int] = (96, 32), seed: int = 0, speed: float = 1.0, supersample: int = 2
) -> AnalyticSequence:
    """A seeded street-like corridor sequence of ``n_frames`` frames at ``size = (W, H)``."""
    poses = corridor_trajectory(n_frames, seed=seed, speed=speed)
    return AnalyticSequence(
        corridor_planes(seed), poses, size, supersample=supersample,
        meta={"scene": "analytic-corridor", "seed": seed, "frames": n_frames, "speed": speed},
    )


def warmed_corridor(n_frames: int, size: tuple[int, int], seed: int = 0) -> AnalyticSequence:
    """:func:`corridor_sequence` with every image ray-cast once (for fixtures that many tests share)."""
    seq = corridor_sequence(n_frames, size, seed)
    for i in range(len(seq)):
        seq.image(i)
    return seq
