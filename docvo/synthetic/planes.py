"""Analytic scenes rendered by ray casting in torch: exact depth, exact brightness constancy.

Textured planes whose colour is a smooth function of position on the plane (a sum of seeded
sinusoids), so any camera pose gives an exact image and depth without a rasteriser.  Used by the
property tests, the convergence tests, the reliability tests (:func:`sliding_plane_frames`) and the
placeholder demo.

World frame = OpenCV camera frame of a camera at the identity; cameras are given by ``T_w_c``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from docvo.geometry.camera import pixel_rays
from docvo.geometry.se3 import pose_exp


@dataclass(frozen=True)
class Texture:
    """Sum-of-sinusoids RGB texture on plane coordinates ``(x, y)`` in metres.

    ``colour_c(x, y) = 0.5 + sum_k a_kc sin(w_k . (x, y) + phi_kc)``, amplitudes scaled so that
    values stay in [0.05, 0.95].  Wavelengths between ``min_wavelength`` and ``max_wavelength``.
    """

    freqs: Tensor  # (K, 2) rad/m
    phases: Tensor  # (K, 3)
    amps: Tensor  # (K, 3)

    @staticmethod
    def random(seed: int, n: int = 24, min_wavelength: float = 0.15, max_wavelength: float = 1.5) -> "Texture":
        g = torch.Generator().manual_seed(seed)
        wl = min_wavelength * (max_wavelength / min_wavelength) ** torch.rand(n, generator=g)
        ang = torch.rand(n, generator=g) * 2 * torch.pi
        freqs = torch.stack([torch.cos(ang), torch.sin(ang)], -1) * (2 * torch.pi / wl)[:, None]
        phases = torch.rand(n, 3, generator=g) * 2 * torch.pi
        amps = torch.rand(n, 3, generator=g)
        amps = amps / amps.sum(0, keepdim=True) * 0.45
        return Texture(freqs.double(), phases.double(), amps.double())

    def __call__(self, xy: Tensor) -> Tensor:
        """``xy (..., 2) -> rgb (..., 3)``."""
        arg = xy.to(torch.float64) @ self.freqs.T  # (..., K)
        return 0.5 + (torch.sin(arg[..., None] + self.phases) * self.amps).sum(-2)


@dataclass(frozen=True)
class Plane:
    """Textured plane ``{X : n . X = d}`` (unit normal ``n``), optionally bounded to
    ``x_min <= X_x <= x_max`` in world x (a strip, for occluders)."""

    normal: tuple[float, float, float]
    offset: float
    texture: Texture
    x_min: float = -float("inf")
    x_max: float = float("inf")

    def axes(self) -> tuple[Tensor, Tensor, Tensor]:
        n = torch.tensor(self.normal, dtype=torch.float64)
        n = n / n.norm()
        helper = torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64)
        if abs(float(n @ helper)) > 0.9:
            helper = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
        e1 = torch.linalg.cross(helper, n)
        e1 = e1 / e1.norm()
        e2 = torch.linalg.cross(n, e1)
        return n, e1, e2


def render_planes(planes: list[Plane], T_w_c: Tensor, K: Tensor, H: int, W: int) -> tuple[Tensor, Tensor, Tensor]:
    """Ray-cast ``planes`` from camera ``T_w_c (4, 4)`` with intrinsics ``K (3, 3)``.

    Returns ``image (3, H, W)`` float64 in [0, 1], ``depth (1, H, W)`` planar z (0 = no hit) and
    ``hit (H, W)`` long, the index of the visible plane (-1 = none).
    """
    T_w_c = T_w_c.to(torch.float64)
    rays_c = pixel_rays(K.to(torch.float64)[None], H, W)[0]  # (H, W, 3), z = 1
    R, o = T_w_c[:3, :3], T_w_c[:3, 3]
    rays_w = rays_c @ R.T
    best = torch.full((H, W), float("inf"), dtype=torch.float64)
    hit = torch.full((H, W), -1, dtype=torch.long)
    image = torch.zeros(H, W, 3, dtype=torch.float64)
    for k, pl in enumerate(planes):
        n, e1, e2 = pl.axes()
        denom = rays_w @ n
        s = (pl.offset - o @ n) / torch.where(denom.abs() < 1e-12, torch.full_like(denom, 1e-12), denom)
        X = o + s[..., None] * rays_w
        ok = (s > 1e-6) & (X[..., 0] >= pl.x_min) & (X[..., 0] <= pl.x_max) & (s < best)
        colour = pl.texture(torch.stack([X @ e1, X @ e2], -1))
        best = torch.where(ok, s, best)
        hit = torch.where(ok, torch.full_like(hit, k), hit)
        image = torch.where(ok[..., None], colour, image)
    depth = torch.where(torch.isfinite(best), best, torch.zeros_like(best))
    return image.permute(2, 0, 1).clamp(0, 1), depth[None], hit


def textured_plane(seed: int = 0, distance: float = 4.0, tilt: tuple[float, float] = (0.1, -0.15)) -> list[Plane]:
    """One large textured plane ``distance`` metres ahead, slightly tilted (so depth varies)."""
    return [Plane(normal=(tilt[0], tilt[1], 1.0), offset=distance, texture=Texture.random(seed))]


def two_planes(seed: int = 0, near: float = 2.0, far: float = 6.0, strip: tuple[float, float] = (-0.4, 0.1)) -> list[Plane]:
    """A fronto-parallel strip (occluder, ``strip`` bounds in world x) at ``near`` metres in front of a
    fronto-parallel background plane at ``far`` metres."""
    return [
        Plane(normal=(0.0, 0.0, 1.0), offset=near, texture=Texture.random(seed + 1), x_min=strip[0], x_max=strip[1]),
        Plane(normal=(0.0, 0.0, 1.0), offset=far, texture=Texture.random(seed)),
    ]


def default_intrinsics(H: int, W: int, dtype: torch.dtype = torch.float64) -> Tensor:
    """KITTI-like intrinsics for a ``W x H`` image (horizontal field of view about 80 degrees)."""
    f = 0.58 * W
    return torch.tensor([[f, 0.0, (W - 1) / 2], [0.0, f, (H - 1) / 2], [0.0, 0.0, 1.0]], dtype=dtype)


def sliding_plane_frames(
    H: int = 16, W: int = 24, dtype: torch.dtype = torch.float32
) -> tuple[list[Tensor], list[Tensor], Tensor, Tensor]:
    """Three frames of :func:`textured_plane` seen by a camera moving 5 cm along +x a frame.

    Returns ``images`` (three ``(1, 3, H, W)``), ``depths`` (three ``(1, 1, H, W)``), ``K (3, 3)``
    and the ground-truth ``T_prev_cur (1, 4, 4)`` of consecutive frames, all in ``dtype``: a tiny
    exact pair / triplet problem for the correction.
    """
    K = default_intrinsics(H, W)
    planes = textured_plane(0)
    images, depths = [], []
    for k in range(3):
        T_w_c = torch.eye(4, dtype=torch.float64)
        T_w_c[0, 3] = 0.05 * k
        img, d, _ = render_planes(planes, T_w_c, K, H, W)
        images.append(img[None].to(dtype))
        depths.append(d[None].to(dtype))
    T = pose_exp(torch.tensor([[0.0, 0.0, 0.0, 0.05, 0.0, 0.0]], dtype=torch.float64)).to(dtype)
    return images, depths, K.to(dtype), T
