"""Umeyama alignment of an estimated trajectory to its ground truth (``none``, ``se3``, ``sim3``).

Frames: the estimate lives in its own world frame ``e`` (poses ``T_e_c``), the ground truth in
``w`` (poses ``T_w_c``). Alignment finds the similarity ``S_w_e = [s R_w_e  t_w_e; 0 1]`` that
minimises ``sum_i |p_w_i - (s R_w_e p_e_i + t_w_e)|^2`` over the camera positions (Umeyama, PAMI
1991), as ``evo``'s ``traj.align(traj_ref, correct_scale=...)`` does (``evo_ape -a`` / ``-as``).
An aligned pose keeps a rigid rotation block: ``T_w_c = [R_w_e R_e_c,  s R_w_e t_e_c + t_w_e]``.

Pose arguments are :class:`~docvo.geometry.trajectory.Trajectory` objects or arrays, which become
one (checked) where they enter; a trajectory is not checked again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from docvo.geometry.trajectory import Trajectory, as_trajectory

AlignMethod = Literal["none", "se3", "sim3"]
ALIGN_METHODS: tuple[AlignMethod, ...] = ("none", "se3", "sim3")


@dataclass(frozen=True)
class Alignment:
    """The similarity ``S_w_e`` taking the estimate's world frame ``e`` into ground truth ``w``.

    ``rotation`` is ``R_w_e`` (3x3), ``translation`` is ``t_w_e`` (3,), ``scale`` is ``s`` (1 unless
    ``method == "sim3"``).
    """

    method: AlignMethod
    rotation: NDArray[np.float64]
    translation: NDArray[np.float64]
    scale: float

    def matrix(self) -> NDArray[np.float64]:
        """The 4x4 similarity ``[s R_w_e  t_w_e; 0 1]`` (what evo stores as ``alignment_transformation_sim3``)."""
        S = np.eye(4)
        S[:3, :3] = self.scale * self.rotation
        S[:3, 3] = self.translation
        return S

    def apply(self, poses_e_c: ArrayLike) -> NDArray[np.float64]:
        """Map estimated poses ``T_e_c (N, 4, 4)`` to ``T_w_c``; rotations stay rigid, positions scale."""
        T = np.array(poses_e_c, dtype=np.float64)
        T[:, :3, 3] = self.scale * T[:, :3, 3] @ self.rotation.T + self.translation
        T[:, :3, :3] = self.rotation @ T[:, :3, :3]
        return T


def umeyama(source: ArrayLike, target: ArrayLike, with_scale: bool) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Least-squares ``(R, t, s)`` with ``target_i ~ s R source_i + t`` for ``(N, 3)`` point sets.

    Same algorithm as ``evo.core.geometry.umeyama_alignment`` (which takes the transposed ``3 x N``
    layout). One deliberate difference: evo refuses a covariance of rank 1 (e.g. a ground truth on a
    straight line, common in synthetic sequences); there the rotation about the line is free, and
    the SVD still gives one of the equally good minimisers, so the residuals (and ATE) are the
    unique least-squares ones. Raises ``ValueError`` for fewer than 3 points, mismatched or
    non-finite input, or a zero covariance (all points of one set coincide).
    """
    x = np.asarray(source, dtype=np.float64)
    y = np.asarray(target, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3 or x.shape != y.shape:
        raise ValueError(f"umeyama: expected two (N, 3) point sets of equal size, got {x.shape} and {y.shape}")
    n = x.shape[0]
    if n < 3:
        raise ValueError(f"umeyama: alignment needs at least 3 poses, got {n}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("umeyama: points must be finite")
    mean_x, mean_y = x.mean(axis=0), y.mean(axis=0)
    xc, yc = x - mean_x, y - mean_y
    sigma_x = float((xc**2).sum()) / n
    cov = yc.T @ xc / n
    u, d, vt = np.linalg.svd(cov)
    if not d[0] > np.finfo(np.float64).eps:
        raise ValueError("umeyama: all positions of one trajectory coincide; alignment is not determined")
    if with_scale and not sigma_x > np.finfo(np.float64).eps:
        raise ValueError("umeyama: the source positions coincide; the Sim(3) scale is not determined")
    s_diag = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0.0:
        s_diag[2] = -1.0  # keep a right-handed rotation (Kabsch)
    R = (u * s_diag) @ vt
    scale = float(d @ s_diag) / sigma_x if with_scale else 1.0
    t = mean_y - scale * R @ mean_x
    return R, t, scale


def align_trajectory(poses_w_c: Trajectory | ArrayLike, poses_e_c: Trajectory | ArrayLike, method: AlignMethod) -> Alignment:
    """Umeyama alignment ``S_w_e`` of the estimate ``T_e_c`` to the ground truth ``T_w_c`` (both ``(N, 4, 4)``).

    ``method``: ``"none"`` (identity), ``"se3"`` (rotation and translation, evo's ``-a``) or
    ``"sim3"`` (also scale, evo's ``-as``). Only camera positions enter the fit. Raises
    ``ValueError`` for an unknown method, invalid or mismatched poses, or (for ``se3``/``sim3``)
    fewer than 3 poses or a degenerate configuration.
    """
    if method not in ALIGN_METHODS:
        raise ValueError(f"unknown alignment {method!r}; choose one of {', '.join(ALIGN_METHODS)}")
    gt = as_trajectory(poses_w_c, "ground truth")
    est = as_trajectory(poses_e_c, "estimate")
    if len(gt) != len(est):
        raise ValueError(f"ground truth has {len(gt)} poses but the estimate has {len(est)}")
    if method == "none":
        return Alignment("none", np.eye(3), np.zeros(3), 1.0)
    R, t, s = umeyama(est.positions, gt.positions, with_scale=method == "sim3")
    return Alignment(method, R, t, s)
