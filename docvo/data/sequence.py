"""The one ``Sequence`` interface (``docs/INTERFACES.md``) and the checks every sequence shares.

Anything with these members is a sequence: :class:`docvo.data.kitti.KittiSequence` (rendered or real
KITTI odometry), :class:`docvo.data.tum_rgbd.TumRgbdSequence`, :class:`docvo.data.euroc.EurocSequence`,
:class:`docvo.data.resize.ResizedSequence`, :class:`docvo.synthetic.corridor.AnalyticSequence`, and
``sim.dataset.InMemorySequence`` (``docvo`` never imports ``sim``; the match is structural).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Sequence(Protocol):
    """What the pipeline reads from a sequence of ``N`` frames.

    ``K`` is the ``(3, 3)`` float64 left-camera intrinsics at the stored resolution ``size = (W, H)``;
    ``poses`` are camera-to-world ``T_w_c (N, 4, 4)`` float64 of the camera ``image`` shows, re-based
    so that the first is the identity (:func:`docvo.geometry.trajectory.rebase_to_first`), or None; ``image(i)`` is float32
    ``(H, W, 3)`` RGB in [0, 1]; ``depth(i)`` float32 ``(H, W)`` planar z in metres (0 = invalid) or
    None; ``explainable_mask(i)`` bool ``(H, W)`` (static Lambertian pixels with geometry) or None;
    ``meta`` says where the data came from (seed and parameters of a render, paths of real data, and
    for the real-data loaders a one-line ``"summary"``).

    Optional, where the data has it: ``times`` ``(N,)`` seconds (KITTI, TUM RGB-D, EuRoC; the TUM
    output's timestamps), and the rendered ground truth of :class:`GroundTruthSequence`.
    """

    K: np.ndarray
    size: tuple[int, int]
    poses: np.ndarray | None
    meta: dict[str, Any]

    def __len__(self) -> int: ...

    def image(self, i: int) -> np.ndarray: ...

    def depth(self, i: int) -> np.ndarray | None: ...

    def explainable_mask(self, i: int) -> np.ndarray | None: ...


class GroundTruthSequence(Sequence, Protocol):
    """A :class:`Sequence` in the rendered layout, with the stereo image and the per-frame and per-pair
    ground truth (each None where the data has none, e.g. for real KITTI):

    ``baseline`` metres (right camera at +x of the left: ``T_left_right`` translation ``(b, 0, 0)``) or
    None; ``image_right(i)`` as ``image``; ``dynamic_mask(i)`` bool ``(H, W)``, pixels on moving
    objects; for pairs ``i >= 1`` (frame ``i`` against frame ``i - 1``): ``occlusion(i)`` bool
    ``(H, W)``, pixels of frame ``i`` whose surface is hidden in frame ``i - 1``, and ``flow(i)``
    float32 ``(H, W, 2)``, ``(u', v') - (u, v)`` where pixel ``(u, v)`` of frame ``i`` lands in frame
    ``i - 1`` (NaN where it has no geometry).
    """

    baseline: float | None

    def image_right(self, i: int) -> np.ndarray | None: ...

    def dynamic_mask(self, i: int) -> np.ndarray | None: ...

    def occlusion(self, i: int) -> np.ndarray | None: ...

    def flow(self, i: int) -> np.ndarray | None: ...


def check_frame_index(i: object, n: int, first: int = 0) -> int:
    """``i`` as an ``int`` in ``[first, n)``, or ``IndexError`` naming the range; ``first = 1`` for the
    per-pair queries (frame ``i`` against frame ``i - 1``)."""
    if not isinstance(i, (int, np.integer)) or isinstance(i, bool) or not first <= i < n:
        what = "pair index (i >= 1: frame i against frame i-1)" if first else "frame index"
        raise IndexError(f"{what} {i!r} out of range [{first}, {n - 1}]")
    return int(i)


def check_frame_image(image: object, size: tuple[int, int], what: str) -> np.ndarray:
    """``image`` as a float ``(H, W, 3)`` array of finite values with ``size = (W, H)``, or ``ValueError``
    naming ``what`` (e.g. ``"image of frame 3"``) and the problem."""
    arr = np.asarray(image)
    W, H = size
    if arr.shape != (H, W, 3):
        raise ValueError(f"{what}: expected an (H, W, 3) = ({H}, {W}, 3) RGB image, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.floating):
        raise ValueError(f"{what}: expected a float image in [0, 1], got dtype {arr.dtype} (divide 8-bit images by 255)")
    if not np.isfinite(arr).all():
        raise ValueError(f"{what}: contains {int((~np.isfinite(arr)).sum())} non-finite value(s) (NaN or inf)")
    return arr
