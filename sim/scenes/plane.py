"""``plane``: one large textured plane in front of the camera (depth/convention unit tests).

World frame z up; the default camera sits at the origin looking along +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim import meshes, textures, trajectories
from sim.scenes.base import DirectionalLight, Scene, SceneObject


@dataclass(frozen=True)
class PlaneParams:
    """Parameters of the ``plane`` scene.

    Attributes:
        distance: metres from the world origin along +x to the plane's centre.
        size: side length of the square plane (m).
        yaw_deg: rotation of the plane about the world z axis (0 = facing the origin).
        texture: 'noise', 'checker', 'bricks', or a path to an image file.
        tile: metres per texture repeat.
        texture_size: texture resolution (pixels per side).
        jitter_translation, jitter_rotation_deg: amplitude of the default camera motion.
    """

    distance: float = 5.0
    size: float = 40.0
    yaw_deg: float = 0.0
    texture: str = "noise"
    tile: float = 2.0
    texture_size: int = 256
    jitter_translation: float = 0.2
    jitter_rotation_deg: float = 2.0


def make_texture(kind: str, size: int, seed: int) -> np.ndarray:
    """Named procedural texture ('noise', 'checker', 'bricks') or an image file path."""
    if kind == "noise":
        return textures.noise_texture(size, seed, beta=0.8)
    if kind == "checker":
        return textures.checker(size, seed)
    if kind == "bricks":
        return textures.bricks(size, seed)
    return textures.image_texture(kind, size)


def plane_pose(p: PlaneParams) -> np.ndarray:
    """T_w_o of the plane: object z (the normal) faces the origin before the yaw."""
    yaw = np.deg2rad(p.yaw_deg)
    T = np.eye(4)
    T[:3, :3] = trajectories.rotation_xyz(0.0, 0.0, yaw) @ np.array(
        [[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    T[:3, 3] = (p.distance, 0.0, 0.0)
    return T


def build(seed: int, p: PlaneParams) -> Scene:
    obj = SceneObject("plane", meshes.quad(p.size, p.size, p.tile), "plane", plane_pose(p))
    base = trajectories.look_at(np.zeros(3), np.array([1.0, 0.0, 0.0]))

    def trajectory(n: int) -> np.ndarray:
        return trajectories.jitter(base, n, seed, p.jitter_translation, p.jitter_rotation_deg)

    return Scene("plane", p, seed, [obj], {"plane": make_texture(p.texture, p.texture_size, seed)},
                 trajectory, lights=[DirectionalLight((1.0, 0.3, -0.5), 0.6)])
