"""Random rigid transforms and trajectories for tests, drawn from a numpy ``Generator`` (numpy and
scipy only): the world-frame offsets and drifting paths the metric tests compare against evo."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation


def random_rigid(rng: np.random.Generator, t_scale: float = 10.0) -> NDArray[np.float64]:
    """A ``(4, 4)`` rigid transform: a uniformly random rotation and a normal translation of
    standard deviation ``t_scale`` per axis.

    Examples:
        >>> import numpy as np
        >>> T = random_rigid(np.random.default_rng(0))
        >>> bool(np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3))), T[3].tolist()
        (True, [0.0, 0.0, 0.0, 1.0])
    """
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    T[:3, 3] = rng.normal(scale=t_scale, size=3)
    return T


def random_walk(rng: np.random.Generator, n: int, step_noise: float) -> NDArray[np.float64]:
    """``n`` poses ``T_w_c (n, 4, 4)`` chained from ``I`` by forward steps (about 1 m along the
    camera's z, each axis perturbed by ``step_noise``) with random turns (0.1 rad per axis).

    Examples:
        >>> import numpy as np
        >>> poses = random_walk(np.random.default_rng(0), 3, 0.0)
        >>> poses.shape, poses[0].tolist() == np.eye(4).tolist()
        ((3, 4, 4), True)
    """
    poses = [np.eye(4)]
    for _ in range(n - 1):
        step = np.eye(4)
        step[:3, :3] = Rotation.from_rotvec(rng.normal(scale=0.1, size=3)).as_matrix()
        step[:3, 3] = np.array([0.0, 0.0, 1.0]) + rng.normal(scale=step_noise, size=3)
        poses.append(poses[-1] @ step)
    return np.stack(poses)
