"""Pose arrays: a trajectory of rigid transforms, checked once where it enters docvo (numpy only).

A :class:`Trajectory` holds ``N`` poses ``T_w_c (N, 4, 4)`` float64, camera to world, frame ``i`` =
pose ``i``, and optionally their timestamps ``(N,)`` in seconds.  It is checked when it is made
(:func:`check_poses`: finite, last row ``[0, 0, 0, 1]``, rotation block orthonormal with
determinant +1, all to :data:`~docvo.geometry.rigidity.RIGID_TOLERANCE`), and what is derived from
it (relative poses, a re-based copy) is not checked again, as evo's ``PosePath3D`` is checked once
by the reader that makes it.  The arrays are read-only, so a checked trajectory stays checked.

The pose maths of the whole package lives here (docs/CONVENTIONS.md: ``T_w_cur = T_w_prev @
T_prev_cur``):

* :func:`relative_poses`: ``T_{i-1<-i} = inv(T_w_{i-1}) @ T_w_i`` (rigid inverse: ``R^T``);
* :func:`chain_poses`: ``T_w_0 = I``, ``T_w_i = T_w_{i-1} @ T_{i-1<-i}``, the order a VO run chains in;
* :func:`rebase_to_first`: ``inv(T_w_c0) @ T_w_c``, the trajectory in its first camera's frame.

>>> import numpy as np
>>> step = np.eye(4); step[0, 3] = 1.0
>>> traj = Trajectory.from_relative(np.stack([step, step]))
>>> traj.poses[:, 0, 3].tolist()
[0.0, 1.0, 2.0]
>>> bool(np.allclose(traj.relative(), step))
True
>>> Trajectory(np.zeros((2, 4, 4)))
Traceback (most recent call last):
...
ValueError: poses: pose 0 has a last row other than [0, 0, 0, 1]
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from docvo.geometry.rigidity import RIGID_TOLERANCE, find_invalid_pose


def check_poses(poses: ArrayLike, name: str = "poses", tol: float = RIGID_TOLERANCE) -> NDArray[np.float64]:
    """Return ``poses`` as a float64 ``(N, 4, 4)`` array of rigid transforms, or raise ``ValueError``.

    The message names ``name``, the first offending pose and why (see
    :func:`~docvo.geometry.rigidity.find_invalid_pose`).
    """
    try:
        T = np.asarray(poses, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an (N, 4, 4) array of numbers ({e})") from None
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise ValueError(f"{name}: expected an (N, 4, 4) array of poses, got shape {T.shape}")
    invalid = find_invalid_pose(T, tol)
    if invalid is not None:
        raise ValueError(f"{name}: pose {invalid[0]} {invalid[1]}")
    return T


def relative_poses(poses_w_c: NDArray[np.float64]) -> NDArray[np.float64]:
    """``T_{i-1<-i} = inv(T_w_{i-1}) @ T_w_i`` for ``i = 1..N-1``: ``(N, 4, 4) -> (N-1, 4, 4)``; the
    inverse of a rigid transform by its transposed rotation, the last row exactly ``[0, 0, 0, 1]``."""
    T = np.asarray(poses_w_c, dtype=np.float64)
    R_prev_t = np.swapaxes(T[:-1, :3, :3], 1, 2)
    out = np.tile(np.eye(4), (len(T) - 1, 1, 1))
    out[:, :3, :3] = R_prev_t @ T[1:, :3, :3]
    out[:, :3, 3] = (R_prev_t @ (T[1:, :3, 3] - T[:-1, :3, 3])[:, :, None])[:, :, 0]
    return out


def chain_poses(relative: NDArray[np.float64]) -> NDArray[np.float64]:
    """``T_w_0 = I``, ``T_w_i = T_w_{i-1} @ T_{i-1<-i}``: ``(N-1, 4, 4) -> (N, 4, 4)``, one product
    a frame in frame order (a run's poses are exactly these products of its relative poses)."""
    poses = np.tile(np.eye(4), (len(relative) + 1, 1, 1))
    for i, T in enumerate(np.asarray(relative, dtype=np.float64), start=1):
        poses[i] = poses[i - 1] @ T
    return poses


def rebase_to_first(poses: NDArray[np.float64]) -> NDArray[np.float64]:
    """``T_w_c (N, 4, 4)`` -> ``inv(T_w_c0) @ T_w_c``: the same trajectory in the first camera's frame,
    whose first pose is set to exactly the identity (the product leaves rounding noise there).

    ``sim.sequence.rebase`` is the renderer's twin (``sim`` cannot import ``docvo``): same formula.
    """
    out = np.linalg.inv(poses[0]) @ poses
    out[0] = np.eye(4)
    return out


def _check_stamps(stamps: ArrayLike | None, n: int, name: str) -> NDArray[np.float64] | None:
    if stamps is None:
        return None
    t = np.asarray(stamps, dtype=np.float64)
    if t.shape != (n,) or not np.isfinite(t).all():
        raise ValueError(f"{name}: {n} poses need {n} finite timestamps, got shape {t.shape}")
    return t


def _read_only(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=np.float64)  # a copy: the caller's array stays writable and unshared
    a.flags.writeable = False
    return a


class Trajectory:
    """``N`` rigid poses ``T_w_c (N, 4, 4)`` float64 and optional timestamps ``(N,)`` (s), checked once.

    Args:
        poses: anything :func:`numpy.asarray` makes an ``(N, 4, 4)`` array of.
        stamps: ``(N,)`` finite seconds, or None.
        name: what the error messages call the poses (``"ground truth"``, ``"estimate"``).

    Raises:
        ValueError: a wrong shape, a non-finite or non-rigid pose (the message names it), or stamps
            of another length or not finite.
    """

    __slots__ = ("poses", "stamps")
    poses: NDArray[np.float64]
    stamps: NDArray[np.float64] | None

    def __init__(self, poses: ArrayLike, stamps: ArrayLike | None = None, *, name: str = "poses") -> None:
        T = check_poses(poses, name)
        self._set(T, _check_stamps(stamps, T.shape[0], name))

    def _set(self, poses: NDArray[np.float64], stamps: NDArray[np.float64] | None) -> None:
        object.__setattr__(self, "poses", _read_only(poses))
        object.__setattr__(self, "stamps", None if stamps is None else _read_only(stamps))

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"a Trajectory is immutable (its poses were checked when it was made); cannot set {key!r}")

    @classmethod
    def _derived(cls, poses: NDArray[np.float64], stamps: NDArray[np.float64] | None = None) -> "Trajectory":
        """A trajectory computed from checked ones by rigid operations: not checked again."""
        out = cls.__new__(cls)
        out._set(poses, stamps)
        return out

    @classmethod
    def from_relative(cls, relative: ArrayLike, stamps: ArrayLike | None = None, *, name: str = "relative poses") -> "Trajectory":
        """The trajectory :func:`chain_poses` makes of checked relative poses ``T_{i-1<-i} (N-1, 4, 4)``."""
        poses = chain_poses(check_poses(relative, name))
        return cls._derived(poses, _check_stamps(stamps, poses.shape[0], name))

    def __len__(self) -> int:
        return int(self.poses.shape[0])

    def __repr__(self) -> str:
        return f"Trajectory({len(self)} poses{'' if self.stamps is None else ', stamped'})"

    def relative(self) -> NDArray[np.float64]:
        """``T_{i-1<-i} (N-1, 4, 4)`` (:func:`relative_poses`)."""
        return relative_poses(self.poses)

    def rebased(self) -> "Trajectory":
        """The same trajectory in its first camera's frame (:func:`rebase_to_first`), stamps kept."""
        return Trajectory._derived(rebase_to_first(self.poses), self.stamps)

    @property
    def positions(self) -> NDArray[np.float64]:
        """``(N, 3)`` camera centres in the world frame (``t_w_c``)."""
        return self.poses[:, :3, 3]


def as_trajectory(poses: "Trajectory | ArrayLike", name: str = "poses") -> Trajectory:
    """``poses`` itself if it is a :class:`Trajectory` (checked when it was made), else a new one:
    the one place a public function turns its pose argument into a checked trajectory."""
    return poses if isinstance(poses, Trajectory) else Trajectory(poses, name=name)
