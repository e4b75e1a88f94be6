"""What counts as a rigid transform: the one rule and the one tolerance for every pose docvo is
given, in a file, an array or a tensor (numpy only: file readers and metrics use it without
importing torch; :func:`docvo.geometry.validation.rigid_mask` applies it to tensors)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: The tolerance on ``max |R^T R - I|``, ``|det R - 1|`` and the last row's deviation from
#: ``[0, 0, 0, 1]`` of every pose docvo is given, in a file or a tensor, float32 or float64: loose
#: enough for poses printed with 6-7 significant digits (KITTI's ground truth) or rounded to float32
#: (errors of 1e-6 to 1e-7), tight enough to refuse any scaled or sheared block (a 0.1 % scale is 2e-3).
RIGID_TOLERANCE = 1e-4


def pose_defects(poses: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per pose of a float64 ``(N, 4, 4)`` stack: ``(finite, last-row deviation, max |R^T R - I|,
    |det R - 1|)``, the deviations measured on an identity in place of a non-finite pose."""
    finite = np.isfinite(poses).all(axis=(1, 2))
    safe = np.where(finite[:, None, None], poses, np.eye(4))
    bottom = np.abs(safe[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    R = safe[:, :3, :3]
    ortho = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    det = np.abs(np.linalg.det(R) - 1.0)
    return finite, bottom, ortho, det


def rigid_mask(poses: NDArray[np.float64], tol: float = RIGID_TOLERANCE) -> NDArray[np.bool_]:
    """``(N,)`` bool: each pose of a float64 ``(N, 4, 4)`` stack is a finite rigid transform (to ``tol``)."""
    finite, bottom, ortho, det = pose_defects(poses)
    return finite & (bottom <= tol) & (ortho <= tol) & (det <= tol)


def find_invalid_pose(poses: NDArray[np.float64], tol: float = RIGID_TOLERANCE) -> tuple[int, str] | None:
    """First pose of a float64 ``(N, 4, 4)`` stack that is not a finite rigid transform, with the reason.

    Returns ``(index, reason)`` or ``None`` when all are valid: entries finite, last row
    ``[0, 0, 0, 1]``, rotation block orthonormal with determinant +1 (each to ``tol``).
    """
    finite, bottom, ortho, det = pose_defects(poses)
    bad = ~finite | (bottom > tol) | (ortho > tol) | (det > tol)
    if not bad.any():
        return None
    i = int(np.argmax(bad))
    if not finite[i]:
        return i, "has non-finite entries"
    if bottom[i] > tol:
        return i, "has a last row other than [0, 0, 0, 1]"
    return i, (
        f"has a non-rigid rotation block (|R^T R - I| = {ortho[i]:.3g}, |det R - 1| = {det[i]:.3g}, "
        f"tolerance {tol:g})"
    )
