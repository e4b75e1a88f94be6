"""Camera motion models. Every function returns camera-to-world poses ``T_w_c`` (N, 4, 4),
float64, OpenCV camera frame (x right, y down, z forward), in a z-up world.
"""

from __future__ import annotations

import numpy as np

from sim.path import Path2D

#: Rotation from a "forward-left-up" body frame (x fwd, y left, z up) to the OpenCV camera
#: frame as columns: camera x = -body y, camera y = -body z, camera z = body x.
BODY_FROM_CAMERA = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rotation_xyz(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotations (..., 3, 3) = Rz(yaw) @ Ry(pitch) @ Rx(roll) (radians)."""
    roll, pitch, yaw = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (roll, pitch, yaw)))
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    R = np.empty(roll.shape + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """Camera at ``eye`` (..., 3) looking at ``target`` (..., 3) with image "up" towards ``up``."""
    eye, target = np.broadcast_arrays(np.asarray(eye, float), np.asarray(target, float))
    z = target - eye
    z = z / np.linalg.norm(z, axis=-1, keepdims=True)
    x = np.cross(-np.asarray(up, float), z)
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    if np.any(norm < 1e-9):
        raise ValueError("look_at: viewing direction parallel to up")
    x = x / norm
    y = np.cross(z, x)
    T = np.zeros(eye.shape[:-1] + (4, 4))
    T[..., :3, 0], T[..., :3, 1], T[..., :3, 2], T[..., :3, 3] = x, y, z, eye
    T[..., 3, 3] = 1.0
    return T


def _smooth_signal(rng: np.random.Generator, n: int, dims: int, min_period: float,
                   max_period: float, components: int = 3) -> np.ndarray:
    """(n, dims) sum of random sinusoids, periods in frames within [min_period, max_period],
    each column with max |amplitude| <= 1."""
    t = np.arange(n, dtype=np.float64)[:, None, None]
    periods = rng.uniform(min_period, max_period, (1, dims, components))
    phases = rng.uniform(0, 2 * np.pi, (1, dims, components))
    weights = rng.uniform(0.5, 1.0, (1, dims, components))
    weights /= weights.sum(axis=2, keepdims=True)
    return (weights * np.sin(2 * np.pi * t / periods + phases)).sum(axis=2)


def driving(path: Path2D, n_frames: int, seed: int, speed: float = 1.0, start: float = 0.0,
            lane_offset: float = -1.75, height: float = 1.65, pitch_deg: float = 0.5,
            roll_deg: float = 0.3, speed_jitter: float = 0.1) -> np.ndarray:
    """A car-mounted camera driving along ``path`` (KITTI-like: ~1 m per frame at 10 Hz).

    Args:
        speed: mean metres per frame; ``speed_jitter``: relative smooth speed variation.
        start: arc length of the first frame; lane_offset: metres left of the centre line
            (negative = right lane); height: camera height (m).
        pitch_deg, roll_deg: amplitude of smooth body pitch/roll oscillations.
    """
    if n_frames < 1:
        raise ValueError("n_frames must be >= 1")
    rng = np.random.default_rng(seed)
    sig = _smooth_signal(rng, n_frames, 3, 20.0, 80.0)
    steps = speed * (1.0 + speed_jitter * sig[:, 0])
    s = start + np.concatenate([[0.0], np.cumsum(steps[:-1])])
    if s[-1] > path.length:
        raise ValueError(f"trajectory needs {s[-1]:.0f} m of path, the path has {path.length:.0f} m")
    body = path.frame(s, lateral=lane_offset, z=height)
    R_tilt = rotation_xyz(np.deg2rad(roll_deg) * sig[:, 1], np.deg2rad(pitch_deg) * sig[:, 2], 0.0)
    T = body.copy()
    T[:, :3, :3] = body[:, :3, :3] @ R_tilt @ BODY_FROM_CAMERA
    return T


def handheld(n_frames: int, seed: int, centre: np.ndarray, extent: np.ndarray,
             yaw_range_deg: float = 180.0, pitch_deg: float = 15.0, roll_deg: float = 5.0,
             period_frames: tuple[float, float] = (60.0, 200.0)) -> np.ndarray:
    """Smooth 6-DoF handheld/MAV motion: the camera wanders within ``centre +- extent`` (3,)
    (z-up world) while its viewing direction sweeps smoothly in yaw (within +-``yaw_range_deg``)
    and pitch (+-``pitch_deg``), with smooth roll (+-``roll_deg``). Periods of all motions lie in
    ``period_frames`` (frames)."""
    if n_frames < 1:
        raise ValueError("n_frames must be >= 1")
    rng = np.random.default_rng(seed)
    eye = np.asarray(centre, float) + np.asarray(extent, float) * _smooth_signal(rng, n_frames, 3, *period_frames)
    ang = _smooth_signal(rng, n_frames, 3, *period_frames)
    yaw, pitch = np.deg2rad(yaw_range_deg) * ang[:, 0], np.deg2rad(pitch_deg) * ang[:, 1]
    direction = np.stack([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), np.sin(pitch)], axis=1)
    T = look_at(eye, eye + direction)
    T[:, :3, :3] = T[:, :3, :3] @ rotation_xyz(0.0, 0.0, np.deg2rad(roll_deg) * ang[:, 2])  # roll about camera z
    return T


def jitter(T_w_c0: np.ndarray, n_frames: int, seed: int, translation: float = 0.2,
           rotation_deg: float = 2.0, period_frames: tuple[float, float] = (15.0, 40.0)) -> np.ndarray:
    """Smooth small 6-DoF motion about a base pose: translations within +-``translation`` m and
    rotations within +-``rotation_deg`` per axis (camera frame)."""
    rng = np.random.default_rng(seed)
    sig = _smooth_signal(rng, n_frames, 6, *period_frames)
    dT = np.tile(np.eye(4), (n_frames, 1, 1))
    a = np.deg2rad(rotation_deg) * sig[:, 3:]
    dT[:, :3, :3] = rotation_xyz(a[:, 0], a[:, 1], a[:, 2])
    dT[:, :3, 3] = translation * sig[:, :3]
    return np.asarray(T_w_c0, float) @ dT


def from_poses(poses: np.ndarray) -> np.ndarray:
    """Validate a user-given list of OpenCV camera-to-world poses (N, 4, 4) (or (N, 3, 4))."""
    P = np.asarray(poses, dtype=np.float64)
    if P.ndim != 3 or P.shape[1:] not in ((4, 4), (3, 4)) or len(P) == 0:
        raise ValueError(f"poses must be (N, 4, 4) or (N, 3, 4), got {P.shape}")
    if P.shape[1] == 3:
        P = np.concatenate([P, np.tile([[[0.0, 0, 0, 1]]], (len(P), 1, 1))], axis=1)
    R = P[:, :3, :3]
    err = np.abs(R @ R.transpose(0, 2, 1) - np.eye(3)).max(axis=(1, 2))
    bad = np.flatnonzero((err > 1e-5) | (np.abs(np.linalg.det(R) - 1) > 1e-5) | ~np.isfinite(P).all(axis=(1, 2)))
    if len(bad):
        raise ValueError(f"poses {bad[:5].tolist()} are not rigid transforms (rotation part not orthonormal)")
    return P
