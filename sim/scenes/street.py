"""``street``: a KITTI-like driving scene along a gently curving road.

Textured two-lane road with dashed centre and solid edge lines, raised sidewalks with kerbs,
building facades (plaster with windows, bricks), poles with traffic rods over the road (thin
occluders), trees with high-frequency foliage, parked cars (glossy) and optionally moving cars
(dynamic objects with their own trajectories). World frame: x east, y north, z up; the road
starts at the origin heading +x. The default camera drives in the right lane (``sim.trajectories.driving``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim import meshes, textures, trajectories
from sim.meshes import MeshData
from sim.path import Path2D
from sim.scenes.base import DirectionalLight, Scene, SceneObject


@dataclass(frozen=True)
class StreetParams:
    """Parameters of the ``street`` scene (lengths in metres).

    Attributes:
        length: road length; the default trajectory needs ``start + frames * speed`` < length.
        max_curvature: largest curvature of the road's bends (1/m; 1/80 = 80 m radius).
        road_half_width: centre line to kerb (lanes at +-1.75 m, parking beyond).
        sidewalk_width: kerb to building line.
        building_depth, building_height_min, building_height_max, building_gap_max: facades.
        pole_spacing: distance between poles (alternating sides); every second one carries a rod
            across the road.
        tree_spacing: mean distance between trees on each side.
        parked_car_prob: probability that a parking slot (every 7 m, both sides) holds a car.
        n_moving_cars: moving cars (even: oncoming lane, odd: ahead in the camera's lane, driving
            3 m/s faster than the default camera so it never catches them up).
        moving_car_speed: speed of the oncoming cars (m/s).
        near_occluder_spacing: mean spacing (m, along the road) of *near occluders* beside the
            camera's lane, 1.5-5 m from its path: posts (1.5-2 m, in front of the parked
            vehicles), poles and small trees on the kerb (4.3-5 m); 0 = none.  With them the parked
            vehicles (2.2-4 m) are the backdrop, so occlusion boundaries inside ``d_m`` = 5 m sweep
            across the image's right side as the camera passes.
        parked_van_share: share of the parked vehicles that are vans (2.1-2.4 m tall) instead of cars.
        n_overtaking_cars: cars overtaking the default camera in the left lane (3.5 m from its
            path), 0.3-0.7 m per frame faster than it; the first starts beside the camera, the
            others 9 m further back each.
        crossing_spacing: one pedestrian or cyclist crosses the road every this many metres of the
            camera's path, timed to cross the camera's lane while the camera is 12-20 m away; 0 = none.
        speed: camera metres per frame of the default trajectory; start: its first arc length.
        texture_size: pixels per texture side.
    """

    length: float = 260.0
    max_curvature: float = 1.0 / 80.0
    road_half_width: float = 6.0
    sidewalk_width: float = 3.0
    building_depth: float = 8.0
    building_height_min: float = 6.0
    building_height_max: float = 16.0
    building_gap_max: float = 3.0
    pole_spacing: float = 20.0
    tree_spacing: float = 11.0
    parked_car_prob: float = 0.45
    n_moving_cars: int = 0
    moving_car_speed: float = 8.0
    near_occluder_spacing: float = 0.0
    parked_van_share: float = 0.0
    n_overtaking_cars: int = 0
    crossing_spacing: float = 0.0
    speed: float = 1.0
    start: float = 5.0
    texture_size: int = 512


KERB = 0.15       # sidewalk height
LANE = 1.75       # lane centre offset


def _curvature(rng: np.random.Generator, p: StreetParams, ds: float) -> np.ndarray:
    s = np.arange(int(np.ceil(p.length / ds)) + 1) * ds
    kappa = np.zeros_like(s)
    for centre in np.arange(40.0, p.length, 70.0) + rng.uniform(-15, 15, len(np.arange(40.0, p.length, 70.0))):
        kappa += rng.uniform(-1, 1) * p.max_curvature * np.exp(-(((s - centre) / rng.uniform(15, 30)) ** 2))
    return np.clip(kappa, -p.max_curvature, p.max_curvature)


def _pose_on(path: Path2D, s: float, lateral: float, z: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    T = path.frame(np.clip(s, 0.0, path.length), lateral, z)
    if yaw:
        T = T @ _yaw(yaw)
    return T


def _yaw(a: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = trajectories.rotation_xyz(0.0, 0.0, a)
    return T


def _offset(mesh: MeshData, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> MeshData:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return meshes.transform(mesh, T)


def car_body(rng: np.random.Generator) -> MeshData:
    """A simple car in its own frame (x forward, z up, standing on z = 0): body, cabin, wheels."""
    L, W = rng.uniform(3.9, 4.6), rng.uniform(1.7, 1.9)
    parts = [_offset(meshes.box((L, W, 0.75), 1.0), z=0.3 + 0.375),
             _offset(meshes.box((L * 0.55, W * 0.9, 0.6), 1.0), x=-0.15 * L, z=1.05 + 0.3)]
    return meshes.concatenate(parts)


def car_wheels(length: float = 4.2, width: float = 1.8) -> MeshData:
    """Four wheels (8-sided cylinders, axes along y) for a car of the given size."""
    wheels = []
    for x in (-0.33 * length, 0.33 * length):
        for y in (-width / 2, width / 2):
            R = np.eye(4)
            R[:3, :3] = trajectories.rotation_xyz(np.pi / 2, 0.0, 0.0)   # axis along y
            R[:3, 3] = (x, y, 0.33)
            cyl = meshes.cylinder(0.33, 0.22, 8, 0.5)
            wheels.append(meshes.transform(_offset(cyl, z=-0.11), R))
    return meshes.concatenate(wheels)


def build(seed: int, p: StreetParams) -> Scene:
    rng = np.random.default_rng(seed)
    ts = p.texture_size
    path = Path2D.from_curvature(p.length, _curvature(rng, p, 0.25), 0.25)
    s = np.arange(0.0, p.length + 1e-9, 2.0)
    pts, hd = path.at(s)
    w, sw = p.road_half_width, p.sidewalk_width
    tex = {
        "asphalt": textures.asphalt(ts, seed),
        "marking": textures.noise_texture(ts // 4, seed + 1, (0.82, 0.82, 0.78), (1.0, 1.0, 0.97), beta=0.6),
        "paving": textures.checker(ts, seed + 2, 8, (0.5, 0.5, 0.48), (0.68, 0.66, 0.62)),
        "kerb": textures.noise_texture(ts // 2, seed + 3, (0.45, 0.45, 0.45), (0.8, 0.8, 0.78), beta=0.7),
        "facade_a": textures.facade(ts, seed + 4, wall=(0.8, 0.72, 0.58)),
        "facade_b": textures.facade(ts, seed + 5, wall=(0.62, 0.66, 0.7)),
        "bricks": textures.bricks(ts, seed + 6, rows=16, cols=6),
        "metal": textures.noise_texture(ts // 4, seed + 7, (0.25, 0.27, 0.3), (0.6, 0.62, 0.66), beta=0.8),
        "bark": textures.noise_texture(ts // 4, seed + 8, (0.18, 0.12, 0.07), (0.5, 0.38, 0.25), beta=0.5),
        "foliage": textures.foliage(ts, seed + 9),
        "tyre": textures.noise_texture(ts // 8, seed + 10, (0.03, 0.03, 0.03), (0.2, 0.2, 0.2), beta=0.5),
        "car_red": textures.noise_texture(ts // 2, seed + 11, (0.45, 0.03, 0.03), (0.9, 0.25, 0.2), beta=1.0),
        "car_blue": textures.noise_texture(ts // 2, seed + 12, (0.05, 0.1, 0.4), (0.35, 0.5, 0.9), beta=1.0),
        "car_silver": textures.noise_texture(ts // 2, seed + 13, (0.45, 0.46, 0.5), (0.9, 0.9, 0.92), beta=1.0),
    }
    objs: list[SceneObject] = []

    def static(name: str, mesh: MeshData, texture: str, T: np.ndarray | None = None, glossy: bool = False) -> None:
        objs.append(SceneObject(name, mesh, texture, np.eye(4) if T is None else T, glossy=glossy))

    # road, markings, sidewalks, kerbs
    static("road", meshes.ribbon(pts, hd, s, w, -w, 0.0, 4.0), "asphalt")
    dashes, lines = [], []
    for s0 in np.arange(2.0, p.length - 4.0, 9.0):
        ss = np.linspace(s0, s0 + 3.0, 3)
        dp, dh = path.at(ss)
        dashes.append(meshes.ribbon(dp, dh, ss, 0.08, -0.08, 0.01, 1.0))
    for lat in (w - 0.4, -(w - 0.4)):
        lines.append(meshes.ribbon(pts, hd, s, lat + 0.08, lat - 0.08, 0.01, 1.0))
    static("markings", meshes.concatenate(dashes + lines), "marking")
    for side in (1.0, -1.0):
        lo, hi = sorted((side * w, side * (w + sw)))
        static(f"sidewalk{side:+.0f}", meshes.ribbon(pts, hd, s, hi, lo, KERB, 2.0), "paving")
        static(f"kerb{side:+.0f}", meshes.wall_ribbon(pts, hd, s, side * w, 0.0, KERB, 1.0), "kerb")

    # buildings: boxes along both sides, long side parallel to the road
    for side in (1.0, -1.0):
        s0, k = 0.0, 0
        while s0 < p.length:
            width = rng.uniform(8.0, 20.0)
            centre = s0 + width / 2
            height = rng.uniform(p.building_height_min, p.building_height_max)
            texture = ("facade_a", "facade_b", "bricks")[rng.integers(3)]
            lat = side * (w + sw + p.building_depth / 2)
            T = _pose_on(path, min(centre, p.length), lat, height / 2)
            static(f"building{side:+.0f}_{k}", meshes.box((width, p.building_depth, height), 6.0), texture, T)
            s0 += width + rng.uniform(0.0, p.building_gap_max)
            k += 1

    # poles on alternating sides; every second carries a traffic rod across the road
    for k, sp in enumerate(np.arange(12.0, p.length - 5.0, p.pole_spacing)):
        side = 1.0 if k % 2 else -1.0
        height = rng.uniform(5.5, 7.0)
        T = _pose_on(path, sp, side * (w + 0.4), KERB)
        static(f"pole{k}", meshes.cylinder(0.08, height, 8, 0.5), "metal", T)
        if k % 2 == 0:
            arm = _offset(meshes.box((0.1, w * 0.9, 0.1), 0.5), y=-side * w * 0.45, z=height - 0.3)
            static(f"rod{k}", arm, "metal", T)

    # trees near the kerb, both sides
    for side in (1.0, -1.0):
        for k, st in enumerate(np.arange(6.0, p.length - 3.0, p.tree_spacing) + rng.uniform(-2, 2)):
            if st > p.length:
                continue
            T = _pose_on(path, st, side * (w + sw - 0.9), KERB)
            h_trunk, r = rng.uniform(2.0, 3.0), rng.uniform(1.2, 2.0)
            static(f"trunk{side:+.0f}_{k}", meshes.cylinder(0.14, h_trunk + r * 0.5, 6, 0.5), "bark", T)
            crown = _offset(meshes.uv_sphere(r, 5, 9, 1.5), z=h_trunk + r * 0.8)
            static(f"crown{side:+.0f}_{k}", crown, "foliage", T)

    # parked cars along both kerbs
    colours = ("car_red", "car_blue", "car_silver")
    # Later additions draw from their own stream, so the default street stays as it was.
    extra = np.random.default_rng([seed, 17])
    for side in (1.0, -1.0):
        for k, sc in enumerate(np.arange(15.0, p.length - 5.0, 7.0)):
            if rng.random() >= p.parked_car_prob:
                continue
            T = _pose_on(path, sc + rng.uniform(-0.5, 0.5), side * (w - 1.2), 0.0, rng.uniform(-0.05, 0.05))
            body = car_body(rng)
            if p.parked_van_share > 0 and extra.random() < p.parked_van_share:
                body = van_body(extra)
            static(f"parked{side:+.0f}_{k}", body, colours[rng.integers(3)], T, glossy=True)
            static(f"parked_wheels{side:+.0f}_{k}", car_wheels(), "tyre", T)

    # moving cars with their own trajectories
    for k in range(p.n_moving_cars):
        oncoming = k % 2 == 0
        s0 = p.start + (rng.uniform(40, 90) if oncoming else rng.uniform(12, 25))
        # cars ahead in the camera's lane pull away (3 m/s faster than the default camera)
        v = -p.moving_car_speed if oncoming else p.speed * 10.0 + 3.0
        lateral = LANE if oncoming else -LANE

        def motion(t: np.ndarray, s0: float = s0, v: float = v, lateral: float = lateral,
                   oncoming: bool = oncoming) -> np.ndarray:
            T = _pose_on(path, s0 + v * np.asarray(t), lateral)
            return T @ _yaw(np.pi) if oncoming else T

        body = meshes.concatenate([car_body(rng), car_wheels()])
        objs.append(SceneObject(f"car{k}", body, colours[k % 3], motion(np.zeros(1))[0],
                                motion=motion, glossy=True))

    if p.near_occluder_spacing > 0:
        objs += _near_occluders(extra, path, p)
    frame_m = p.speed * 10.0     # camera metres per second at the scene's 10 fps
    for k in range(p.n_overtaking_cars):
        s0, v = p.start + 2.0 - 9.0 * k, frame_m + extra.uniform(3.0, 7.0)

        def overtake(t: np.ndarray, s0: float = s0, v: float = v) -> np.ndarray:
            return _pose_on(path, s0 + v * np.asarray(t), LANE)

        body = meshes.concatenate([car_body(extra), car_wheels()])
        objs.append(SceneObject(f"overtaking{k}", body, colours[k % 3], overtake(np.zeros(1))[0],
                                motion=overtake, glossy=True))
    if p.crossing_spacing > 0:
        objs += _crossers(extra, path, p, frame_m)

    def trajectory(n: int) -> np.ndarray:
        if p.start + n * p.speed * 1.15 > p.length:
            from sim.scenes import MAX_LENGTH_M  # the package imports this module first

            need = p.start + n * p.speed * 1.2 + 30
            if need > MAX_LENGTH_M:
                most = int((MAX_LENGTH_M - 30 - p.start) / (p.speed * 1.2))
                raise ValueError(f"a street holds at most {most} frames at {p.speed} m/frame (its length is at most "
                                 f"{MAX_LENGTH_M:g} m): use fewer frames")
            raise ValueError(f"street of {p.length:.0f} m is too short for {n} frames at {p.speed} m/frame; set the scene "
                             f"parameter length={need:.0f} (docvo render --param length={need:.0f}, docvo study --scene-param "
                             f"length={need:.0f})")
        return trajectories.driving(path, n, seed, speed=p.speed, start=p.start, lane_offset=-LANE)

    return Scene("street", p, seed, objs, tex, trajectory,
                 lights=[DirectionalLight((0.35, 0.45, -0.82), 0.6)], ambient=0.45,
                 background=(0.63, 0.76, 0.92), fps=10.0)


def _near_occluders(rng: np.random.Generator, path: Path2D, p: StreetParams) -> list[SceneObject]:
    """Posts 1.5-2 m right of the camera's path (in front of the parked vehicles), poles and small
    trees on the right kerb (4.3-5 m).  Lateral offsets are relative to the default camera's lane
    (``-LANE``).  Objects this near must be tall to be seen at all: a KITTI-like image spans only
    +-15 deg vertically (+-0.5 m at 2 m), so a 1 m bollard 2 m away lies below the image."""
    objs = []
    s, k = 8.0, 0
    while s < p.length - 5.0:
        kind = rng.choice(["post", "post", "pole", "tree"])
        if kind == "post":
            lat = -(LANE + rng.uniform(1.5, 1.8))
            mesh, texture, z = meshes.cylinder(rng.uniform(0.08, 0.16), rng.uniform(2.6, 3.4), 8, 0.5), "metal", 0.0
        elif kind == "pole":
            lat = -(LANE + rng.uniform(4.3, 4.6))
            mesh, texture, z = meshes.cylinder(0.09, rng.uniform(3.5, 4.5), 8, 0.5), "metal", KERB
        else:
            lat = -(LANE + rng.uniform(4.5, 5.0))
            h, r = rng.uniform(2.0, 2.5), rng.uniform(0.5, 0.8)
            mesh = meshes.concatenate([meshes.cylinder(0.12, h, 6, 0.5), _offset(meshes.uv_sphere(r, 5, 9, 1.5), z=h + r * 0.7)])
            texture, z = "foliage", KERB
        objs.append(SceneObject(f"near_{kind}{k}", mesh, texture, _pose_on(path, s, lat, z)))
        s += p.near_occluder_spacing * rng.uniform(0.6, 1.4)
        k += 1
    return objs


def van_body(rng: np.random.Generator) -> MeshData:
    """A van in its own frame (x forward, z up, on z = 0): a 2.1-2.4 m tall box on wheels."""
    L, W, H = rng.uniform(4.8, 5.4), rng.uniform(1.9, 2.0), rng.uniform(1.8, 2.1)
    return _offset(meshes.box((L, W, H), 1.0), z=0.3 + H / 2)


def pedestrian(rng: np.random.Generator) -> MeshData:
    """A standing person (about 1.75 m), facing +x."""
    h = rng.uniform(1.6, 1.9)
    return meshes.concatenate([
        _offset(meshes.box((0.3, 0.5, 0.55 * h - 0.1), 1.0), z=0.45 * h + (0.55 * h - 0.1) / 2),     # torso
        _offset(meshes.box((0.25, 0.35, 0.45 * h), 1.0), z=0.225 * h),                                # legs
        _offset(meshes.uv_sphere(0.11, 4, 8, 1.0), z=h - 0.11),                                      # head
    ])


def cyclist(rng: np.random.Generator) -> MeshData:
    """A person on a bicycle (about 1.8 m long, 1.8 m tall), riding along +x."""
    wheels = []
    for x in (-0.55, 0.55):
        R = np.eye(4)
        R[:3, :3] = trajectories.rotation_xyz(np.pi / 2, 0.0, 0.0)
        R[:3, 3] = (x, 0.0, 0.35)
        wheels.append(meshes.transform(_offset(meshes.cylinder(0.35, 0.05, 10, 0.5), z=-0.025), R))
    rider = _offset(pedestrian(rng), z=0.35)
    return meshes.concatenate(wheels + [_offset(meshes.box((1.1, 0.08, 0.08), 0.5), z=0.6), rider])


def _crossers(rng: np.random.Generator, path: Path2D, p: StreetParams, frame_m: float) -> list[SceneObject]:
    """Pedestrians (1.2-1.6 m/s) and cyclists (3-5 m/s) crossing the road, one every
    ``crossing_spacing`` m of the camera's path, each crossing the camera's lane (``-LANE``) when
    the camera (at its mean speed) is 12-20 m away, in either direction."""
    objs = []
    colours = ("car_red", "car_blue", "car_silver")
    for k, sc in enumerate(np.arange(p.start + 14.0, p.length - 5.0, p.crossing_spacing)):
        sc = sc + rng.uniform(-2.0, 2.0)
        is_cyclist = rng.random() < 0.4
        v = rng.uniform(3.0, 5.0) if is_cyclist else rng.uniform(1.2, 1.6)
        direction = rng.choice([-1.0, 1.0])
        t_cross = max(sc - rng.uniform(12.0, 20.0) - p.start, 0.0) / frame_m
        mesh = cyclist(rng) if is_cyclist else pedestrian(rng)

        def cross(t: np.ndarray, sc: float = sc, v: float = v, d: float = direction, t0: float = t_cross) -> np.ndarray:
            t = np.atleast_1d(np.asarray(t, dtype=np.float64))
            lateral = np.clip(-LANE + d * v * (t - t0), -(p.road_half_width + 2.0), p.road_half_width + 2.0)
            road = _pose_on(path, sc, 0.0)
            T = np.repeat((road @ _yaw(d * np.pi / 2))[None], len(t), axis=0)
            T[:, :3, 3] += lateral[:, None] * road[:3, 1]       # road frame: y points left
            return T

        objs.append(SceneObject(f"{'cyclist' if is_cyclist else 'pedestrian'}{k}", mesh, colours[rng.integers(3)],
                                cross(np.zeros(1))[0], motion=cross))
    return objs
