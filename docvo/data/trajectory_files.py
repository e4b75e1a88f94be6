"""Trajectory files in KITTI odometry and TUM RGB-D formats, compatible with ``evo``.

* KITTI: one pose a line, 12 numbers, the row-major top 3x4 block of ``T_w_c`` (camera to world),
  no index column. The line order is the frame order.
* TUM: ``timestamp tx ty tz qx qy qz qw`` a line: the position of camera in world and the unit
  quaternion of ``R_w_c``, scalar last.

Writing matches ``evo.tools.file_interface.write_kitti_poses_file`` / ``write_tum_trajectory_file``
(``numpy.savetxt`` style: single spaces, ``%.18e``, so float64 survives a round trip exactly; the
quaternion is written with ``qw >= 0``). ``sim.writer.format_kitti_poses`` writes a rendered
sequence's ``poses.txt`` with the same ``%.18e``. Every write goes through
:func:`docvo.data.atomic.atomic_file` (temporary file, fsync, ``os.replace``), so a reader never sees
half a file.

Reading accepts everything evo's readers accept (lines starting with ``#`` are comments, a UTF-8
BOM is skipped, TUM quaternions are normalised) and, more leniently, any run of whitespace between
numbers and blank lines. Malformed input raises :class:`TrajectoryFileError` naming the file and
the 1-based line: a wrong number of columns, a non-number, a non-finite value, a non-rigid KITTI
rotation block or a zero TUM quaternion (docvo's one rigidity rule,
:mod:`docvo.geometry.rigidity`). :func:`read_kitti` is the one KITTI pose parser: the KITTI
sequence reader (:mod:`docvo.data.kitti`) reads ``poses.txt`` with it.  The readers return plain
float64 arrays (their public form, which the loaders re-base); the writers take arrays or a
:class:`docvo.geometry.trajectory.Trajectory`, which is not checked again.
"""

from __future__ import annotations

import os
from typing import Iterator, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from docvo.data.atomic import atomic_file
from docvo.errors import DataFormatError
from docvo.geometry.rigidity import find_invalid_pose
from docvo.geometry.trajectory import Trajectory, as_trajectory

PathLike = Union[str, "os.PathLike[str]"]

KITTI_COLUMNS = 12
TUM_COLUMNS = 8


class TrajectoryFileError(DataFormatError):
    """A trajectory file that cannot be read or written; the message starts with ``path[:line]: ``."""


def _rows(path: PathLike, columns: int, fmt: str) -> Iterator[tuple[int, NDArray[np.float64]]]:
    """Yield ``(line number, values)`` for every data line, checking the column count and finiteness."""
    try:
        with open(path, encoding="utf-8-sig") as f:
            lines = f.readlines()
    except (OSError, UnicodeDecodeError) as e:
        raise TrajectoryFileError(f"{path}: cannot read {fmt} trajectory: {e}") from e
    for number, line in enumerate(lines, start=1):
        if line.startswith("#") or not line.strip():
            continue
        fields = line.split()
        if len(fields) != columns:
            raise TrajectoryFileError(
                f"{path}:{number}: {fmt} trajectory lines have {columns} numbers, this one has {len(fields)}"
            )
        try:
            values = np.array([float(x) for x in fields])
        except ValueError as e:
            raise TrajectoryFileError(f"{path}:{number}: not a number in {fmt} trajectory line ({e})") from e
        if not np.isfinite(values).all():
            raise TrajectoryFileError(f"{path}:{number}: non-finite value in {fmt} trajectory line")
        yield number, values


def read_kitti(path: PathLike) -> NDArray[np.float64]:
    """Read a KITTI pose file into ``T_w_c`` of shape ``(N, 4, 4)``, float64."""
    rows = list(_rows(path, KITTI_COLUMNS, "KITTI"))
    if not rows:
        raise TrajectoryFileError(f"{path}: KITTI trajectory file has no poses")
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :] = np.stack([values for _, values in rows]).reshape(-1, 3, 4)
    invalid = find_invalid_pose(poses)
    if invalid is not None:
        raise TrajectoryFileError(f"{path}:{rows[invalid[0]][0]}: KITTI pose {invalid[1]}")
    return poses


def check_increasing_stamps(path: PathLike, stamps: list[float], lines: list[int], what: str) -> None:
    """Refuse timestamps that repeat or go back, naming the file and both lines: a repeated stamp
    would give two frames one pose (or score one pose twice), and nearest-stamp association
    assumes time order."""
    def shown(stamp: float) -> str:
        # integer stamps (EuRoC's nanoseconds) as the file writes them, not as a rounded float
        return str(stamp) if isinstance(stamp, (int, np.integer)) else repr(float(stamp))

    for k in range(1, len(stamps)):
        if not stamps[k] > stamps[k - 1]:
            how = "repeats" if stamps[k] == stamps[k - 1] else "comes before"
            raise TrajectoryFileError(f"{path}:{lines[k]}: {what} timestamp {shown(stamps[k])} {how} line {lines[k - 1]}'s "
                                      f"({shown(stamps[k - 1])}); timestamps must increase: sort the lines by time or "
                                      "delete the repeated one")


def read_tum(path: PathLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Read a TUM trajectory file: timestamps ``(N,)`` (s, strictly increasing) and ``T_w_c``
    ``(N, 4, 4)``, float64.

    Quaternions are normalised, as evo does; one with norm below 1e-12 is an error (evo would
    silently turn it into the identity).
    """
    stamps, poses, lines = [], [], []
    for number, values in _rows(path, TUM_COLUMNS, "TUM"):
        lines.append(number)
        quat_xyzw = values[4:]
        norm = np.linalg.norm(quat_xyzw)
        if norm < 1e-12:
            raise TrajectoryFileError(f"{path}:{number}: zero quaternion in TUM trajectory line")
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_quat(quat_xyzw / norm).as_matrix()
        pose[:3, 3] = values[1:4]
        stamps.append(values[0])
        poses.append(pose)
    if not poses:
        raise TrajectoryFileError(f"{path}: TUM trajectory file has no poses")
    check_increasing_stamps(path, stamps, lines, "TUM trajectory")
    return np.array(stamps), np.stack(poses)


def read_trajectory_stamped(path: PathLike) -> tuple[NDArray[np.float64] | None, NDArray[np.float64]]:
    """Timestamps ``(N,)`` (``None`` for KITTI, which has none) and ``T_w_c (N, 4, 4)`` from a KITTI
    (12 columns) or TUM (8 columns) file, told apart by the first data line's columns; the error of
    that format's reader is raised as it is (a TUM file with a NaN or a zero quaternion is reported
    as such, not as a KITTI line of the wrong length)."""
    columns, number = _first_columns(path)
    if columns == TUM_COLUMNS:
        return read_tum(path)
    if columns == KITTI_COLUMNS or columns is None:  # None: empty, the KITTI reader says so
        return None, read_kitti(path)
    raise TrajectoryFileError(f"{path}:{number}: {columns} numbers on a line; a KITTI trajectory has {KITTI_COLUMNS} "
                              f"a line, a TUM trajectory {TUM_COLUMNS}")


def _first_columns(path: PathLike) -> tuple[int | None, int]:
    """Column count and line number of the first data line (``None`` if there is none)."""
    try:
        with open(path, encoding="utf-8-sig") as f:
            for number, line in enumerate(f, start=1):
                if line.strip() and not line.startswith("#"):
                    return len(line.split()), number
    except (OSError, UnicodeDecodeError) as e:
        raise TrajectoryFileError(f"{path}: cannot read trajectory: {e}") from e
    return None, 0


def _write_atomic(path: PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`docvo.data.atomic.atomic_file`)."""
    try:
        with atomic_file(path, "w") as f:
            f.write(text)
    except OSError as e:
        raise TrajectoryFileError(f"{path}: cannot write trajectory: {e}") from e


def _format_rows(mat: NDArray[np.float64]) -> str:
    """``numpy.savetxt(..., delimiter=" ")`` text: ``%.18e`` per value, one row a line."""
    # %.18e (19 significant digits) rather than the minimal exact %.16e (17): both round-trip float64
    # exactly, and this one is numpy.savetxt's default, so our files are byte-identical to evo's.
    return "".join(" ".join(f"{v:.18e}" for v in row) + "\n" for row in mat)


def write_kitti(path: PathLike, poses_w_c: Trajectory | ArrayLike) -> None:
    """Write ``T_w_c (N, 4, 4)`` as a KITTI pose file (top 3x4 block, row-major, 12 numbers a line)."""
    T = as_trajectory(poses_w_c, f"{path}: poses").poses
    if T.shape[0] == 0:
        raise TrajectoryFileError(f"{path}: refusing to write a trajectory with no poses")
    _write_atomic(path, _format_rows(T[:, :3, :].reshape(-1, KITTI_COLUMNS)))


def write_tum(path: PathLike, timestamps: ArrayLike, poses_w_c: Trajectory | ArrayLike) -> None:
    """Write timestamps ``(N,)`` (s) and ``T_w_c (N, 4, 4)`` as ``timestamp tx ty tz qx qy qz qw`` lines."""
    T = as_trajectory(poses_w_c, f"{path}: poses").poses
    stamps = np.asarray(timestamps, dtype=np.float64)
    if stamps.shape != (T.shape[0],):
        raise TrajectoryFileError(f"{path}: {T.shape[0]} poses but timestamps of shape {stamps.shape}")
    if T.shape[0] == 0:
        raise TrajectoryFileError(f"{path}: refusing to write a trajectory with no poses")
    if not np.isfinite(stamps).all():
        raise TrajectoryFileError(f"{path}: non-finite timestamps")
    quat_xyzw = Rotation.from_matrix(T[:, :3, :3]).as_quat()
    quat_xyzw *= np.where(quat_xyzw[:, 3:] < 0.0, -1.0, 1.0)
    _write_atomic(path, _format_rows(np.column_stack([stamps, T[:, :3, 3], quat_xyzw])))
