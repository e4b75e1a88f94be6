"""``boxes``: a textured ground, a back wall and a few boxes (occlusion tests, teaching).

World frame z up; the default camera stands at (0, 0, 1.5) looking along +x with small smooth
6-DoF motion. Optional moving boxes slide along straight lines (dynamic objects).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim import meshes, textures, trajectories
from sim.scenes.base import DirectionalLight, Scene, SceneObject


@dataclass(frozen=True)
class BoxesParams:
    """Parameters of the ``boxes`` scene.

    Attributes:
        n_boxes: static boxes placed at random in x in [4, 12] m, y in [-4, 4] m.
        n_moving: boxes that move along straight lines at ``moving_speed`` m/s.
        moving_speed: speed of the moving boxes (m/s).
        wall_distance: x of the back wall (m).
        texture_size: pixels per texture side.
        jitter_translation, jitter_rotation_deg: amplitude of the default camera motion.
    """

    n_boxes: int = 5
    n_moving: int = 0
    moving_speed: float = 2.0
    wall_distance: float = 16.0
    texture_size: int = 256
    jitter_translation: float = 0.3
    jitter_rotation_deg: float = 3.0


def _translation(x: float, y: float, z: float, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = trajectories.rotation_xyz(0.0, 0.0, yaw)
    T[:3, 3] = (x, y, z)
    return T


def build(seed: int, p: BoxesParams) -> Scene:
    if p.n_boxes < 0 or p.n_moving < 0:
        raise ValueError("n_boxes and n_moving must be >= 0")
    rng = np.random.default_rng(seed)
    ts = p.texture_size
    tex = {
        "ground": textures.checker(ts, seed, squares=8, dark=(0.25, 0.3, 0.25), light=(0.7, 0.75, 0.65)),
        "wall": textures.bricks(ts, seed + 1),
        "box": textures.noise_texture(ts, seed + 2, (0.15, 0.1, 0.35), (0.95, 0.8, 0.4), beta=0.8),
        "mover": textures.noise_texture(ts, seed + 3, (0.4, 0.05, 0.05), (1.0, 0.7, 0.6), beta=0.8),
    }
    objs = [
        SceneObject("ground", meshes.quad(80.0, 80.0, 2.0), "ground", _translation(10.0, 0.0, 0.0)),
        SceneObject("wall", meshes.transform(meshes.quad(60.0, 12.0, 3.0),
                                             _rot_to_face_minus_x()), "wall",
                    _translation(p.wall_distance, 0.0, 6.0)),
    ]
    for i in range(p.n_boxes):
        ext = rng.uniform(0.6, 2.0, 3)
        T = _translation(rng.uniform(4, 12), rng.uniform(-4, 4), ext[2] / 2, rng.uniform(-0.6, 0.6))
        objs.append(SceneObject(f"box{i}", meshes.box(tuple(ext), 1.0), "box", T))
    for i in range(p.n_moving):
        ext = np.array([1.0, 1.0, 1.0])
        x0, y0 = rng.uniform(5, 9), rng.choice([-4.0, 4.0])
        vy = -np.sign(y0) * p.moving_speed

        def motion(t: np.ndarray, x0: float = x0, y0: float = y0, vy: float = vy) -> np.ndarray:
            T = np.tile(np.eye(4), (len(t), 1, 1))
            T[:, 0, 3], T[:, 1, 3], T[:, 2, 3] = x0, y0 + vy * t, ext[2] / 2
            return T

        objs.append(SceneObject(f"mover{i}", meshes.box(tuple(ext), 0.5), "mover",
                                motion(np.zeros(1))[0], motion=motion))
    base = trajectories.look_at(np.array([0.0, 0.0, 1.5]), np.array([10.0, 0.0, 0.7]))

    def trajectory(n: int) -> np.ndarray:
        return trajectories.jitter(base, n, seed, p.jitter_translation, p.jitter_rotation_deg)

    return Scene("boxes", p, seed, objs, tex, trajectory,
                 lights=[DirectionalLight((0.4, 0.3, -0.85), 0.65)], ambient=0.35)


def _rot_to_face_minus_x() -> np.ndarray:
    """Rotate a quad (normal +z) so that its normal is world -x (facing the origin)."""
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return T
