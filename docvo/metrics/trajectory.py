"""Trajectory error metrics: KITTI relative errors (RTE/RRE), ATE and frame-to-frame RPE.

Inputs are float64 ``(N, 4, 4)`` camera-to-world poses: ground truth ``T_w_c`` and the estimate
``T_e_c`` in its own world frame ``e`` (for a VO run chained from ``T_e_c0 = I``), as
:class:`~docvo.geometry.trajectory.Trajectory` objects or arrays (checked once, where they enter:
:func:`evaluate` hands its checked trajectories on). Frame ``i`` of one trajectory corresponds to
frame ``i`` of the other; nothing here reads files or syncs stamps.

* KITTI devkit (``evaluate_odometry.cpp``): distances along the **ground-truth** path, start frames
  every ``step_size = 10`` frames, end frame = first ``l`` with ``dist[l] > dist[f] + length``,
  ``E = inv(inv(P_est_f) P_est_l) @ (inv(P_gt_f) P_gt_l)``, ``t_err = |E_t| / length``,
  ``r_err = acos(clamp((trace(E_R) - 1) / 2, -1, 1)) / length``, scores are means over all pooled
  segments (not per-length means). Reported as RTE in % and RRE in deg per 100 m. The devkit
  computes in float32; this is float64, with the devkit's literal ``acos`` (angles below its float64
  resolution, ~6e-8 rad, count as 0) and its general matrix inverse, so two identical files score
  RRE 0 whatever their printed precision.  The segment lengths
  are a parameter and travel with the result; :func:`default_segment_lengths` gives the devkit's
  for every path of 350 m or more.
* ATE: RMSE of ``|t_w_c_gt - t_w_c_aligned|`` after Umeyama alignment (``none``/``se3``/``sim3``,
  see :mod:`docvo.metrics.alignment`), as ``evo_ape --pose_relation trans_part [-a | -as]``.
* RPE: consecutive pairs (delta 1 frame), no alignment, as ``evo_rpe --delta 1 --delta_unit f``:
  ``E_i = inv(inv(Q_i) Q_i+1) @ (inv(P_i) P_i+1)`` with ``Q`` the ground truth and ``P`` the
  estimate; translation error ``|E_t|`` (m), rotation error ``angle(E_R)`` (deg).

Degenerate input raises ``ValueError`` with a message naming the problem.  The one NaN is by design:
:func:`evaluate` on a path that no segment fits still returns ATE and RPE (as evo does), with RTE
and RRE NaN and the reason in ``EvaluationResult.kitti_note``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from docvo.geometry.trajectory import Trajectory, as_trajectory
from docvo.metrics.alignment import ALIGN_METHODS, Alignment, AlignMethod, align_trajectory

KITTI_SEGMENT_LENGTHS: tuple[float, ...] = (100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0)
KITTI_STEP_SIZE = 10
#: Paths at least this long get the devkit's lengths by default (every KITTI odometry sequence is).
DEVKIT_LENGTHS_FROM_M = 350.0


#: ``1 - cos`` below this (rotations under ~6e-8 rad) counts as no rotation (see kitti_segments).
_ACOS_FLOOR = 8 * np.finfo(np.float64).eps


class NoSegmentError(ValueError):
    """No KITTI segment fits the ground-truth path (every length is longer than the path)."""


Poses = Trajectory | ArrayLike


def _check_pair(poses_w_c: Poses, poses_e_c: Poses) -> tuple[Trajectory, Trajectory]:
    gt = as_trajectory(poses_w_c, "ground truth")
    est = as_trajectory(poses_e_c, "estimate")
    if len(gt) != len(est):
        raise ValueError(f"ground truth has {len(gt)} poses but the estimate has {len(est)}")
    if len(gt) < 2:
        raise ValueError(f"need at least 2 poses, got {len(gt)}")
    return gt, est


def _format_lengths(lengths: Sequence[float] | NDArray[np.float64]) -> str:
    """``"100, 200"``: segment lengths for messages and reports."""
    return ", ".join(f"{float(x):g}" for x in lengths)


def _relative(T: NDArray[np.float64], i: NDArray[np.intp], j: NDArray[np.intp]) -> NDArray[np.float64]:
    """``inv(T[i]) @ T[j]``, batched over index arrays (the general inverse: :func:`_inverse`)."""
    return _inverse(T[i]) @ T[j]


def _inverse(T: NDArray[np.float64]) -> NDArray[np.float64]:
    """``inv(T)`` of a ``(M, 4, 4)`` stack by the general matrix inverse, as the devkit does: a pose
    file's rotations are orthonormal only to its printed digits, and the transpose of such a
    rotation is not its inverse (two identical 7-digit files would score RRE ~1e-5 deg/100 m)."""
    return np.linalg.inv(T)


def _rotation_angle(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle (rad) of ``(M, 3, 3)`` rotations via ``atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2)``.

    Precise near 0 and pi, unlike ``acos``; equals evo's ``so3_log_angle`` (rotvec norm).
    """
    w = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    return np.arctan2(0.5 * np.linalg.norm(w, axis=1), 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0))


@dataclass(frozen=True)
class ErrorStatistics:
    """Summary of per-pose errors, the statistics ``evo`` prints (same definitions, population std)."""

    rmse: float
    mean: float
    median: float
    std: float
    min: float
    max: float
    sse: float
    count: int

    @classmethod
    def of(cls, errors: ArrayLike) -> "ErrorStatistics":
        """Statistics of a non-empty 1-D array of finite errors."""
        e = np.asarray(errors, dtype=np.float64)
        if e.ndim != 1 or e.size == 0 or not np.isfinite(e).all():
            raise ValueError("error statistics need a non-empty 1-D array of finite values")
        sse = float(np.sum(e**2))
        return cls(
            rmse=float(np.sqrt(sse / e.size)),
            mean=float(np.mean(e)),
            median=float(np.median(e)),
            std=float(np.std(e)),
            min=float(np.min(e)),
            max=float(np.max(e)),
            sse=sse,
            count=int(e.size),
        )


def path_distances(poses_w_c: Poses) -> NDArray[np.float64]:
    """Cumulative distance (m) along the camera positions: ``dist[0] = 0``, ``(N,)`` (devkit ``trajectoryDistances``)."""
    steps = np.linalg.norm(np.diff(as_trajectory(poses_w_c, "ground truth").positions, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


@dataclass(frozen=True)
class KittiSegments:
    """Every KITTI devkit segment: start/end frame, nominal length (m), ``t_err`` (m/m), ``r_err`` (rad/m)."""

    first_frame: NDArray[np.intp]
    last_frame: NDArray[np.intp]
    length: NDArray[np.float64]
    t_err: NDArray[np.float64]
    r_err: NDArray[np.float64]

    @property
    def rte_percent(self) -> float:
        """Relative translation error: mean ``t_err`` over all pooled segments, in %."""
        return float(np.mean(self.t_err)) * 100.0

    @property
    def rre_deg_per_100m(self) -> float:
        """Relative rotation error: mean ``r_err`` over all pooled segments, in deg per 100 m."""
        return float(np.degrees(np.mean(self.r_err))) * 100.0


def kitti_segments(
    poses_w_c: Poses,
    poses_e_c: Poses,
    segment_lengths: Sequence[float] = KITTI_SEGMENT_LENGTHS,
    step_size: int = KITTI_STEP_SIZE,
) -> KittiSegments:
    """The devkit's ``calcSequenceErrors``: all segments, ordered by start frame then length.

    Raises ``ValueError`` for invalid poses, non-positive lengths or step, or when no segment fits
    (every length longer than the ground-truth path from every start frame).
    """
    gt, est = _check_pair(poses_w_c, poses_e_c)
    lengths = np.asarray(segment_lengths, dtype=np.float64)
    if lengths.ndim != 1 or lengths.size == 0 or not (np.isfinite(lengths).all() and (lengths > 0).all()):
        raise ValueError(f"segment lengths must be a non-empty list of positive numbers, got {list(segment_lengths)}")
    if np.unique(lengths).size != lengths.size:
        raise ValueError(f"segment lengths must be distinct, got {list(segment_lengths)}")
    if int(step_size) != step_size or step_size < 1:
        raise ValueError(f"step size must be a positive integer, got {step_size}")
    dist = path_distances(gt)
    first = np.repeat(np.arange(0, len(gt), int(step_size)), lengths.size)
    length = np.tile(lengths, first.size // lengths.size)
    # First index l with dist[l] > dist[first] + length (dist is non-decreasing), as the devkit's
    # lastFrameFromSegmentLength; N means "sequence not long enough".
    last = np.searchsorted(dist, dist[first] + length, side="right")
    ok = last < len(gt)
    if not ok.any():
        raise NoSegmentError(
            f"no KITTI segment fits: the ground-truth path is {dist[-1]:.3f} m long, shorter than every "
            f"segment length {_format_lengths(lengths)} m; pass shorter segment lengths"
        )
    first, last, length = first[ok], last[ok], length[ok]
    E = _inverse(_relative(est.poses, first, last)) @ _relative(gt.poses, first, last)
    t_err = np.linalg.norm(E[:, :3, 3], axis=1) / length
    cos = np.clip(0.5 * (np.trace(E[:, :3, :3], axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    # acos turns float64 rounding of an identity (1 - cos ~ eps) into ~2e-8 rad: below that
    # resolution the angle is 0, so identical trajectories score exactly 0
    cos = np.where(1.0 - cos <= _ACOS_FLOOR, 1.0, cos)
    r_err = np.arccos(cos) / length
    return KittiSegments(first, last, length, t_err, r_err)


def position_errors(
    poses_w_c: Poses, poses_e_c: Poses, alignment: AlignMethod = "se3"
) -> tuple[NDArray[np.float64], Alignment]:
    """Per-frame ``|t_w_c_gt - t_w_c_aligned|`` (m) after Umeyama ``alignment``, ``(N,)``, and the fit.

    ATE is the RMSE of these errors (evo APE w.r.t. translation part).
    """
    gt, est = _check_pair(poses_w_c, poses_e_c)
    fit = align_trajectory(gt, est, alignment)
    return np.linalg.norm(gt.positions - fit.apply(est.poses)[:, :3, 3], axis=1), fit


def ate_rmse(poses_w_c: Poses, poses_e_c: Poses, alignment: AlignMethod = "se3") -> float:
    """Absolute trajectory error: RMSE (m) of positions after Umeyama ``alignment``."""
    return ErrorStatistics.of(position_errors(poses_w_c, poses_e_c, alignment)[0]).rmse


def frame_to_frame_errors(
    poses_w_c: Poses, poses_e_c: Poses
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-pair RPE for consecutive frames: translation error (m) and rotation error (deg), each ``(N-1,)``."""
    gt, est = _check_pair(poses_w_c, poses_e_c)
    i = np.arange(len(gt) - 1)
    E = _inverse(_relative(gt.poses, i, i + 1)) @ _relative(est.poses, i, i + 1)
    return np.linalg.norm(E[:, :3, 3], axis=1), np.degrees(_rotation_angle(E[:, :3, :3]))


@dataclass(frozen=True)
class EvaluationResult:
    """All metrics of one estimate against its ground truth, with the settings that produced them.

    ``segment_lengths`` (m) are the requested KITTI lengths and ``segments_per_length`` how many
    segments each contributed (0 for a length longer than the path from every start frame).
    RTE is in %, RRE in deg/100 m (``r_err`` rad/m * 180/pi * 100). ``ate``, ``rpe_trans`` (m) and
    ``rpe_rot`` (deg) are full statistics; their ``rmse`` is the headline number.  Where no
    segment fits the path, RTE and RRE are NaN and ``kitti_note`` says why.
    """

    num_poses: int
    segment_lengths: tuple[float, ...]
    step_size: int
    segments_per_length: tuple[int, ...]
    rte_percent: float
    rre_deg_per_100m: float
    alignment: AlignMethod
    alignment_scale: float
    ate: ErrorStatistics
    rpe_trans: ErrorStatistics
    rpe_rot: ErrorStatistics
    kitti_note: str = ""

    @property
    def has_kitti(self) -> bool:
        """Whether RTE and RRE were computed (some segment fits the path)."""
        return self.num_segments > 0

    @property
    def devkit_lengths(self) -> bool:
        """Whether the segment lengths are the KITTI devkit's (only then are RTE and RRE
        comparable with published KITTI figures)."""
        return tuple(self.segment_lengths) == KITTI_SEGMENT_LENGTHS

    @property
    def num_segments(self) -> int:
        """Number of pooled KITTI segments behind RTE and RRE."""
        return sum(self.segments_per_length)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (plain floats, ints, lists, strings)."""
        d = asdict(self)
        d["segment_lengths"] = list(self.segment_lengths)
        d["segments_per_length"] = list(self.segments_per_length)
        d["num_segments"] = self.num_segments
        d["devkit_lengths"] = self.devkit_lengths
        for k in ("rte_percent", "rre_deg_per_100m"):   # strict JSON: absent, not NaN
            if not np.isfinite(d[k]):
                d[k] = None
        return d

    def __str__(self) -> str:
        return (
            f"RTE {self.rte_percent:.4f} %  RRE {self.rre_deg_per_100m:.4f} deg/100m "
            f"(segment lengths {_format_lengths(self.segment_lengths)} m, {self.num_segments} segments)  "
            f"ATE {self.ate.rmse:.4f} m ({self.alignment})  "
            f"RPE {self.rpe_trans.rmse:.4f} m / {self.rpe_rot.rmse:.4f} deg"
        )


def evaluate(
    poses_w_c: Poses,
    poses_e_c: Poses,
    segment_lengths: Sequence[float] = KITTI_SEGMENT_LENGTHS,
    alignment: AlignMethod = "se3",
    step_size: int = KITTI_STEP_SIZE,
) -> EvaluationResult:
    """RTE, RRE, ATE and RPE of the estimate ``T_e_c`` against ground truth ``T_w_c`` (both ``(N, 4, 4)``).

    KITTI errors use the unaligned poses (they are invariant to a global rigid motion of either
    trajectory); ATE uses ``alignment``; RPE is frame-to-frame without alignment.  A path that no
    segment fits gets NaN RTE/RRE and the reason in ``kitti_note``.
    """
    if alignment not in ALIGN_METHODS:
        raise ValueError(f"unknown alignment {alignment!r}; choose one of {', '.join(ALIGN_METHODS)}")
    gt, est = _check_pair(poses_w_c, poses_e_c)
    lengths = tuple(float(x) for x in segment_lengths)
    note = ""
    try:
        seg = kitti_segments(gt, est, segment_lengths, step_size)
    except NoSegmentError as e:   # ATE and RPE are still defined; say why RTE/RRE are not
        note = str(e)
        per_length, rte, rre = tuple(0 for _ in lengths), float("nan"), float("nan")
    else:
        per_length = tuple(int(np.count_nonzero(seg.length == x)) for x in lengths)
        rte, rre = seg.rte_percent, seg.rre_deg_per_100m
    ate, fit = position_errors(gt, est, alignment)
    rpe_t, rpe_r = frame_to_frame_errors(gt, est)
    return EvaluationResult(
        num_poses=len(gt),
        segment_lengths=lengths,
        step_size=int(step_size),
        segments_per_length=per_length,
        rte_percent=rte,
        rre_deg_per_100m=rre,
        alignment=alignment,
        alignment_scale=fit.scale,
        ate=ErrorStatistics.of(ate),
        rpe_trans=ErrorStatistics.of(rpe_t),
        rpe_rot=ErrorStatistics.of(rpe_r),
        kitti_note=note,
    )


_NICE_STEPS = (1.0, 2.0, 5.0, 10.0, 25.0)


def default_segment_lengths(gt_w_c: Poses) -> tuple[float, ...]:
    """The KITTI devkit's 100, 200, ..., 800 m for a ground-truth path of 350 m or more (every KITTI
    odometry sequence: lengths a path cannot hold contribute no segment, as in the devkit); below
    that, the devkit's lengths scaled to the path, ``step * (1..8)`` with ``step`` the largest of
    1, 2, 5, 10, 25 m such that ``8 step <= 0.6 * path length`` (1 m if none).

    A 150 m street gets 10, 20, ..., 80 m; KITTI 10 (920 m) gets 100..800 m.  Scaled lengths make
    short synthetic drives measurable but are not comparable with published KITTI figures
    (:attr:`EvaluationResult.devkit_lengths` says which a result used).
    """
    length = float(path_distances(gt_w_c)[-1])
    if length >= DEVKIT_LENGTHS_FROM_M:
        return KITTI_SEGMENT_LENGTHS
    fitting = [s for s in _NICE_STEPS if 8 * s <= 0.6 * length]
    step = fitting[-1] if fitting else _NICE_STEPS[0]
    return tuple(step * k for k in range(1, 9))
