"""Input checks for the public entry points: each error names the argument and what was expected."""

from __future__ import annotations

from typing import TypeVar

import numpy as np
import torch
from torch import Tensor

from docvo.geometry.rigidity import RIGID_TOLERANCE, pose_defects
from docvo.geometry.rigidity import rigid_mask as _rigid_mask


#: Floating-point types the core computes in.  Half precision is refused up front: ``torch.linalg``
#: (rotation checks, ``inv(K)``) has no CPU kernels for it and the energies lose the sub-pixel
#: precision that the correction relies on.
SUPPORTED_DTYPES = (torch.float32, torch.float64)


def check_tensor(name: str, x: object, ndim: int | None = None, channels: int | None = None) -> Tensor:
    """Check that ``x`` is a non-empty, finite float32/float64 tensor with ``ndim`` dims (and
    ``channels`` at dim 1)."""
    if not isinstance(x, Tensor):
        raise TypeError(f"{name}: expected a torch.Tensor, got {type(x).__name__}")
    if not x.is_floating_point():
        raise TypeError(f"{name}: expected a floating-point tensor (float32 or float64), got {x.dtype}")
    if x.dtype not in SUPPORTED_DTYPES:
        raise TypeError(f"{name}: expected float32 or float64, got {x.dtype} (convert with .float())")
    if ndim is not None and x.ndim != ndim:
        raise ValueError(f"{name}: expected {ndim} dimensions, got shape {tuple(x.shape)}")
    if channels is not None and x.shape[1] != channels:
        raise ValueError(f"{name}: expected {channels} channel(s) at dim 1, got shape {tuple(x.shape)}")
    if x.numel() == 0:
        raise ValueError(f"{name}: empty tensor of shape {tuple(x.shape)} (every dimension must be >= 1)")
    # The sum is finite iff every element is, except when finite values overflow it: one vectorised
    # reduction (isfinite().all() costs ~20x more, 1.7 ms for an 832x256 image), and the exact
    # test only when the sum is not finite.
    if not torch.isfinite(x.sum()) and not torch.isfinite(x).all():
        bad = int((~torch.isfinite(x)).sum())
        raise ValueError(f"{name}: contains {bad} non-finite value(s) (NaN or inf)")
    return x


def check_image(name: str, x: object) -> Tensor:
    """An image batch ``(B, C, H, W)``."""
    return check_tensor(name, x, ndim=4)


#: A shape pattern, kornia's ``KORNIA_CHECK_SHAPE`` style: an ``int`` is a fixed size, a string
#: (``"B"``, ``"H"``, ``"W"``) any size.
Shape = tuple[int | str, ...]
#: The correction's map layout, and a single map's (a depth source's, a pipeline frame's).
BATCH_MAP: Shape = ("B", 1, "H", "W")
MAP: Shape = ("H", "W")
Map = TypeVar("Map", Tensor, np.ndarray)


def _check_map(name: str, x: object, shape: Shape) -> None:
    """``x`` a float tensor (:func:`check_tensor`: dtype, non-empty, finite) or numpy array of finite
    values, with ``len(shape)`` dims and the fixed sizes of ``shape``."""
    if isinstance(x, Tensor):
        fixed = [(d, n) for d, n in enumerate(shape) if isinstance(n, int)]
        check_tensor(name, x, ndim=len(shape), channels=dict(fixed).get(1))
        return
    a = np.asarray(x)
    if a.ndim != len(shape) or any(a.shape[d] != n for d, n in enumerate(shape) if isinstance(n, int)):
        raise ValueError(f"{name}: expected an ({', '.join(map(str, shape))}) map, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: contains {int((~np.isfinite(a)).sum())} non-finite value(s) (NaN or inf)")


def check_depth(name: str, x: Map, shape: Shape = BATCH_MAP) -> Map:
    """Planar depth in metres, 0 marking invalid pixels: finite, ``>= 0``, of ``shape``
    (``(B, 1, H, W)`` tensors for the correction; a numpy ``(H, W)`` map with ``shape=MAP``)."""
    _check_map(name, x, shape)
    if (x < 0).any():
        raise ValueError(f"{name}: depth must be >= 0 (0 marks invalid pixels), found negative values")
    return x


def check_explainability(name: str, x: Map, shape: Shape = BATCH_MAP) -> Map:
    """An explainability map ``M_e``, a per-pixel weight: finite, in ``[0, 1]``, of ``shape`` (as
    :func:`check_depth`)."""
    _check_map(name, x, shape)
    if (x < 0).any() or (x > 1).any():
        raise ValueError(f"{name}: explainability must lie in [0, 1]")
    return x


def rigid_mask(T: Tensor) -> Tensor:
    """``(B,)`` bool: each ``(4, 4)`` of ``T (B, 4, 4)`` is a finite rigid transform by docvo's one
    rule (:func:`docvo.geometry.rigidity.rigid_mask`, applied to a float64 copy on the CPU: a
    tensor and the same poses in a file are accepted or refused alike, whatever their dtype)."""
    return torch.from_numpy(_rigid_mask(_float64_numpy(T)))


def _float64_numpy(T: Tensor) -> np.ndarray:
    return T.detach().to("cpu", torch.float64).numpy()


def check_pose(name: str, x: object) -> Tensor:
    """A batch of rigid transforms ``(B, 4, 4)`` with a last row ``[0, 0, 0, 1]`` (docvo's one rule,
    :func:`docvo.geometry.rigidity.find_invalid_pose`)."""
    x = check_tensor(name, x, ndim=3)
    if x.shape[-2:] != (4, 4):
        raise ValueError(f"{name}: expected shape (B, 4, 4), got {tuple(x.shape)}")
    _, bottom, ortho, det = pose_defects(_float64_numpy(x))
    if bottom.max() > RIGID_TOLERANCE:
        raise ValueError(f"{name}: last row of each transform must be [0, 0, 0, 1]")
    if ortho.max() > RIGID_TOLERANCE or det.max() > RIGID_TOLERANCE:
        raise ValueError(f"{name}: rotation block is not a proper rotation (max |R^T R - I| = {ortho.max():.3g}, "
                         f"|det R - 1| = {det.max():.3g}; tolerance {RIGID_TOLERANCE:g})")
    return x


def check_intrinsics(name: str, K: object, batch: int) -> Tensor:
    """``K`` as ``(3, 3)`` or ``(B, 3, 3)``, returned as ``(batch, 3, 3)``.

    ``K`` must be a pinhole matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` with ``fx, fy > 0``:
    :func:`docvo.geometry.camera.project` divides by the point's z (not by ``(K p)_z``), which equals the
    homogeneous coordinate only when the last row is ``[0, 0, 1]``; and an upper-triangular ``K`` with
    positive focal lengths is invertible (``backproject`` uses ``inv(K)``).
    """
    K = check_tensor(name, K)
    if K.shape == (3, 3):
        K = K.expand(batch, 3, 3)
    if K.ndim != 3 or K.shape[-2:] != (3, 3) or K.shape[0] not in (1, batch):
        raise ValueError(f"{name}: expected shape (3, 3) or ({batch}, 3, 3), got {tuple(K.shape)}")
    K = K.expand(batch, 3, 3)
    if (K[:, 0, 0] <= 0).any() or (K[:, 1, 1] <= 0).any():
        raise ValueError(f"{name}: focal lengths fx, fy must be positive")
    last = torch.tensor([0.0, 0.0, 1.0], dtype=K.dtype, device=K.device)
    if (K[:, 2, :] - last).abs().max() > 1e-6:
        raise ValueError(f"{name}: last row must be [0, 0, 1], got {K[0, 2, :].tolist()}")
    if K[:, 1, 0].abs().max() > 1e-6:
        raise ValueError(f"{name}: K[1, 0] must be 0 (upper-triangular pinhole matrix: zero lower triangle)")
    return K


def broadcast_batch(name: str, x: Tensor, batch: int) -> Tensor:
    """Expand a leading batch of 1 to ``batch`` (no copy); any other mismatch is an error."""
    if x.shape[0] == batch:
        return x
    if x.shape[0] == 1:
        return x.expand(batch, *x.shape[1:])
    raise ValueError(f"{name}: batch size {x.shape[0]} does not match {batch} (and is not 1)")


def check_same_device_dtype(**tensors: Tensor) -> None:
    """All tensors on one device with one dtype."""
    items = list(tensors.items())
    ref_name, ref = items[0]
    for name, t in items[1:]:
        if t.device != ref.device:
            raise ValueError(f"{name} is on {t.device} but {ref_name} is on {ref.device}")
        if t.dtype != ref.dtype:
            raise TypeError(f"{name} has dtype {t.dtype} but {ref_name} has {ref.dtype}")
