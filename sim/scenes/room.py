"""``room``: a EuRoC-like indoor scene for 6-DoF handheld/MAV motion.

A closed room (textured walls, one brick wall, plank floor, ceiling) with furniture: tables,
shelves, boxes, a sofa, posters on the walls. World frame: z up, origin at the floor's centre.
The default camera wanders smoothly through the room looking around (``sim.trajectories.handheld``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim import meshes, textures, trajectories
from sim.meshes import MeshData
from sim.scenes.base import DirectionalLight, Scene, SceneObject


@dataclass(frozen=True)
class RoomParams:
    """Parameters of the ``room`` scene (metres).

    Attributes:
        width, depth, height: room size along x, y, z.
        n_tables, n_shelves, n_boxes: furniture counts (placed at random, near the walls).
        n_posters: textured posters on the walls.
        camera_extent: half-size (x, y, z) of the region the default camera wanders in.
        period_frames: (min, max) period of the camera's wandering, in frames.
        texture_size: pixels per texture side.
    """

    width: float = 8.0
    depth: float = 6.0
    height: float = 3.0
    n_tables: int = 2
    n_shelves: int = 2
    n_boxes: int = 6
    n_posters: int = 4
    camera_extent: tuple[float, float, float] = (1.5, 1.0, 0.3)
    period_frames: tuple[float, float] = (150.0, 400.0)
    texture_size: int = 512


def _at(x: float, y: float, z: float, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = trajectories.rotation_xyz(0.0, 0.0, yaw)
    T[:3, 3] = (x, y, z)
    return T


def _inward_quad(w: float, h: float, tile: float, centre: np.ndarray, normal: np.ndarray) -> MeshData:
    """A quad (w x h) centred at ``centre`` with its normal along ``normal`` (a world axis);
    for walls the quad's y axis (texture v) is world +z."""
    n = np.asarray(normal, float)
    up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.5 else np.array([0.0, 1.0, 0.0])
    x = np.cross(up, n)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(n, x), n])
    T[:3, 3] = centre
    return meshes.transform(meshes.quad(w, h, tile), T)


def table(rng: np.random.Generator) -> MeshData:
    L, W, H = rng.uniform(1.2, 2.0), rng.uniform(0.7, 1.0), rng.uniform(0.72, 0.8)
    parts = [meshes.transform(meshes.box((L, W, 0.05), 0.5), _at(0, 0, H - 0.025))]
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(meshes.transform(meshes.box((0.06, 0.06, H - 0.05), 0.5),
                                          _at(sx * (L / 2 - 0.06), sy * (W / 2 - 0.06), (H - 0.05) / 2)))
    return meshes.concatenate(parts)


def shelf(rng: np.random.Generator) -> MeshData:
    L, D, H = rng.uniform(1.0, 1.8), 0.4, rng.uniform(1.6, 2.2)
    parts = [meshes.transform(meshes.box((L, 0.03, H), 0.5), _at(0, D / 2, H / 2))]
    for side in (-1, 1):
        parts.append(meshes.transform(meshes.box((0.03, D, H), 0.5), _at(side * L / 2, 0, H / 2)))
    for z in np.linspace(0.05, H - 0.02, 5):
        parts.append(meshes.transform(meshes.box((L, D, 0.03), 0.5), _at(0, 0, z)))
    return meshes.concatenate(parts)


def build(seed: int, p: RoomParams) -> Scene:
    rng = np.random.default_rng(seed)
    ts = p.texture_size
    W, D, H = p.width, p.depth, p.height
    tex = {
        "plaster": textures.noise_texture(ts, seed, (0.42, 0.4, 0.36), (0.95, 0.93, 0.88), beta=0.7),
        "bricks": textures.bricks(ts, seed + 1, rows=12, cols=4),
        "floor": textures.planks(ts, seed + 2),
        "ceiling": textures.noise_texture(ts, seed + 3, (0.7, 0.7, 0.7), (0.97, 0.97, 0.97), beta=0.6),
        "wood": textures.planks(ts // 2, seed + 4, boards=3, base=(0.45, 0.3, 0.16)),
        "cardboard": textures.noise_texture(ts // 2, seed + 5, (0.45, 0.32, 0.18), (0.85, 0.68, 0.45), beta=0.6),
        "fabric": textures.noise_texture(ts // 2, seed + 6, (0.1, 0.2, 0.3), (0.4, 0.6, 0.75), beta=0.4),
        "poster": textures.checker(ts // 2, seed + 7, 8, (0.1, 0.1, 0.15), (0.95, 0.85, 0.3)),
        "poster2": textures.foliage(ts // 2, seed + 8),
    }
    objs: list[SceneObject] = []

    def add(name: str, mesh: MeshData, texture: str, T: np.ndarray | None = None) -> None:
        objs.append(SceneObject(name, mesh, texture, np.eye(4) if T is None else T))

    add("floor", _inward_quad(W, D, 1.5, np.array([0, 0, 0.0]), np.array([0, 0, 1.0])), "floor")
    add("ceiling", _inward_quad(W, D, 2.0, np.array([0, 0, H]), np.array([0, 0, -1.0])), "ceiling")
    walls = [("wall_e", W / 2, 0, (-1, 0), D), ("wall_w", -W / 2, 0, (1, 0), D),
             ("wall_n", 0, D / 2, (0, -1), W), ("wall_s", 0, -D / 2, (0, 1), W)]
    for k, (name, x, y, n, length) in enumerate(walls):
        add(name, _inward_quad(length, H, 2.0, np.array([x, y, H / 2]), np.array([n[0], n[1], 0.0])),
            "bricks" if k == 0 else "plaster")

    def near_wall(margin: float) -> tuple[float, float, float]:
        """Random spot within ``margin`` of a wall, and a yaw with the object's +y to the wall."""
        k = rng.integers(4)
        if k < 2:
            x = (W / 2 - margin) * (1 if k == 0 else -1)
            return x, rng.uniform(-D / 2 + 1, D / 2 - 1), (np.pi / 2 if k == 0 else -np.pi / 2) - np.pi
        y = (D / 2 - margin) * (1 if k == 2 else -1)
        return rng.uniform(-W / 2 + 1, W / 2 - 1), y, (0.0 if k == 2 else np.pi)

    for k in range(p.n_shelves):
        x, y, yaw = near_wall(0.3)
        add(f"shelf{k}", shelf(rng), "wood", _at(x, y, 0.0, yaw))
    for k in range(p.n_tables):
        add(f"table{k}", table(rng), "wood",
            _at(rng.uniform(-W / 3, W / 3), rng.uniform(-D / 3, D / 3), 0.0, rng.uniform(0, np.pi)))
    for k in range(p.n_boxes):
        ext = rng.uniform(0.3, 0.7, 3)
        x, y, yaw = near_wall(0.8)
        add(f"box{k}", meshes.box(tuple(ext), 0.5), "cardboard", _at(x, y, ext[2] / 2, yaw + rng.uniform(-0.5, 0.5)))
    sofa = meshes.concatenate([meshes.transform(meshes.box((2.0, 0.9, 0.45), 0.7), _at(0, 0, 0.225)),
                               meshes.transform(meshes.box((2.0, 0.2, 0.5), 0.7), _at(0, 0.35, 0.7))])
    x, y, yaw = near_wall(0.6)
    add("sofa", sofa, "fabric", _at(x, y, 0.0, yaw))
    for k in range(p.n_posters):
        name, x, y, n, length = walls[k % 4]
        along = rng.uniform(-length / 2 + 1, length / 2 - 1)
        centre = np.array([x, y, rng.uniform(1.4, 2.0)], float)
        centre[:2] += np.array([-n[1], n[0]]) * along + np.array(n) * 0.01
        add(f"poster{k}", _inward_quad(rng.uniform(0.6, 1.0), rng.uniform(0.5, 0.8), 0.5, centre,
                                       np.array([n[0], n[1], 0.0])), ("poster", "poster2")[k % 2])

    centre = np.array([0.0, 0.0, 1.4])

    def trajectory(n: int) -> np.ndarray:
        return trajectories.handheld(n, seed, centre, np.array(p.camera_extent), yaw_range_deg=180.0,
                                     pitch_deg=15.0, roll_deg=5.0, period_frames=p.period_frames)

    return Scene("room", p, seed, objs, tex, trajectory,
                 lights=[DirectionalLight((0.2, 0.3, -0.93), 0.5), DirectionalLight((-0.5, -0.2, -0.3), 0.2)],
                 ambient=0.4, background=(0.0, 0.0, 0.0), fps=20.0)
