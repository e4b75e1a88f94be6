"""Hypothesis strategies for poses, intrinsics, depth maps, images and sub-pixel positions.

Use them to property-test your own warps and losses, the way ``hypothesis.extra.numpy`` serves numpy
users::

    from hypothesis import given
    from docvo.testing import strategies as st_docvo

    @given(st_docvo.pose_vectors())
    def test_roundtrip(xi): ...

All strategies draw float64 torch tensors (convert with ``.float()`` where float32 is wanted).
Rotation angles deliberately include the neighbourhoods of 0 and pi, where naive axis-angle code
breaks, and sub-pixel positions are kept ``margin`` away from integers, where bilinear sampling has
kinks that defeat finite-difference gradient checks.
"""

from __future__ import annotations

import math

import torch
from hypothesis import strategies as st
from torch import Tensor

__all__ = [
    "unit_vectors",
    "rotation_angles",
    "rotation_vectors",
    "translations",
    "pose_vectors",
    "small_pose_vectors",
    "intrinsics",
    "depth_maps",
    "images",
    "subpixel",
]

_finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def unit_vectors(draw: st.DrawFn) -> Tensor:
    """Uniform-ish unit 3-vectors (normalised Gaussian-free draw, away from the zero vector)."""
    v = draw(st.lists(st.floats(-1, 1, **_finite), min_size=3, max_size=3).filter(lambda v: sum(x * x for x in v) > 1e-4))
    t = torch.tensor(v, dtype=torch.float64)
    return t / t.norm()


def rotation_angles(max_angle: float = math.pi) -> st.SearchStrategy[float]:
    """Angles in ``[0, max_angle]`` with extra weight near 0 (down to 1e-12) and near pi."""
    near_zero = st.floats(0, 1e-3, **_finite) | st.sampled_from([0.0, 1e-12, 1e-8, 1e-6])
    generic = st.floats(0, max_angle, **_finite)
    parts = [near_zero, generic]
    if max_angle >= math.pi:
        near_pi = st.floats(0, 1e-2, **_finite).map(lambda e: math.pi - e) | st.sampled_from(
            [math.pi - 1e-9, math.pi - 1e-6, math.pi - 1e-4]
        )
        parts.append(near_pi)
    return st.one_of(*parts)


@st.composite
def rotation_vectors(draw: st.DrawFn, max_angle: float = math.pi) -> Tensor:
    """Axis-angle vectors ``(3,)`` with ``|r| <= max_angle`` (angles near 0 and pi included)."""
    return draw(unit_vectors()) * draw(rotation_angles(max_angle))


@st.composite
def translations(draw: st.DrawFn, max_norm: float = 10.0) -> Tensor:
    """Translations ``(3,)`` in metres with components in ``[-max_norm, max_norm]``."""
    return torch.tensor(draw(st.lists(st.floats(-max_norm, max_norm, **_finite), min_size=3, max_size=3)), dtype=torch.float64)


@st.composite
def pose_vectors(draw: st.DrawFn, max_angle: float = math.pi, max_translation: float = 10.0) -> Tensor:
    """The paper's pose vectors ``xi = (r, t)``, shape ``(6,)``."""
    return torch.cat([draw(rotation_vectors(max_angle)), draw(translations(max_translation))])


def small_pose_vectors(max_angle: float = 0.05, max_translation: float = 0.2) -> st.SearchStrategy[Tensor]:
    """Relative poses of a camera between consecutive frames (for warping a scene a few metres away)."""
    return pose_vectors(max_angle=max_angle, max_translation=max_translation)


@st.composite
def intrinsics(draw: st.DrawFn, H: int, W: int) -> Tensor:
    """Pinhole ``K (3, 3)`` for a ``W x H`` image: focal 0.4-1.5 W, principal point near the centre,
    ``fy/fx`` in [0.9, 1.1], zero skew."""
    fx = draw(st.floats(0.4, 1.5, **_finite)) * W
    fy = fx * draw(st.floats(0.9, 1.1, **_finite))
    cx = (W - 1) / 2 + draw(st.floats(-0.1, 0.1, **_finite)) * W
    cy = (H - 1) / 2 + draw(st.floats(-0.1, 0.1, **_finite)) * H
    return torch.tensor([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], dtype=torch.float64)


@st.composite
def depth_maps(draw: st.DrawFn, H: int, W: int, min_depth: float = 0.5, max_depth: float = 50.0, smooth: bool = True) -> Tensor:
    """Positive depth maps ``(1, H, W)``: a random plane-like ramp plus (optionally) smooth bumps,
    clipped to ``[min_depth, max_depth]``."""
    seed = draw(st.integers(0, 2**31 - 1))
    base = draw(st.floats(min_depth, max_depth, **_finite))
    g = torch.Generator().manual_seed(seed)
    v, u = torch.meshgrid(torch.linspace(-1, 1, H, dtype=torch.float64), torch.linspace(-1, 1, W, dtype=torch.float64), indexing="ij")
    a, b = (torch.rand(2, generator=g, dtype=torch.float64) - 0.5) * 0.4 * base
    d = base + a * u + b * v
    if smooth:
        coarse = torch.rand(1, 1, 4, 4, generator=g, dtype=torch.float64)
        bumps = torch.nn.functional.interpolate(coarse, size=(H, W), mode="bicubic", align_corners=True)[0, 0]
        d = d + (bumps - 0.5) * 0.2 * base
    return d.clamp(min_depth, max_depth)[None]


@st.composite
def images(draw: st.DrawFn, H: int, W: int, C: int = 3) -> Tensor:
    """Smooth random images ``(C, H, W)`` in [0, 1] (bicubic upsampling of a coarse random grid,
    so bilinear sampling is well conditioned)."""
    seed = draw(st.integers(0, 2**31 - 1))
    g = torch.Generator().manual_seed(seed)
    coarse = torch.rand(1, C, max(H // 4, 2), max(W // 4, 2), generator=g, dtype=torch.float64)
    return torch.nn.functional.interpolate(coarse, size=(H, W), mode="bicubic", align_corners=True)[0].clamp(0, 1)


def subpixel(low: float, high: float, margin: float = 0.1) -> st.SearchStrategy[float]:
    """Coordinates in ``[low, high]`` whose fractional part is in ``[margin, 1 - margin]``."""
    lo, hi = math.floor(low), math.ceil(high)
    return st.tuples(st.integers(lo, hi - 1), st.floats(margin, 1 - margin, **_finite)).map(sum).filter(lambda x: low <= x <= high)
