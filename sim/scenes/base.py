"""Scene description shared by all scene builders and the renderer (no OpenGL here).

A scene is a list of textured meshes in a world frame (z up for the built-in scenes), some
static and some moving with their own trajectories, plus lights and a background colour.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from sim.meshes import MeshData

#: Object motion: times in seconds (N,) -> object-to-world poses T_w_o (N, 4, 4).
Motion = Callable[[np.ndarray], np.ndarray]
#: Camera path suggested by the scene: number of frames -> T_w_c (N, 4, 4), OpenCV convention.
TrajectoryFn = Callable[[int], np.ndarray]


@dataclass(frozen=True)
class DirectionalLight:
    """A light at infinity. ``direction`` is the world direction light travels in (unit (3,))."""

    direction: tuple[float, float, float]
    intensity: float = 1.0
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass
class SceneObject:
    """One textured mesh.

    Attributes:
        name: unique within the scene.
        mesh: geometry in the object frame.
        texture: key into ``Scene.textures``.
        T_w_o: (4, 4) object-to-world pose of a static object.
        motion: None for static objects, else the object's trajectory (see ``Motion``).
        glossy: rendered with a specular (non-Lambertian) material in 'specular' shading.
    """

    name: str
    mesh: MeshData
    texture: str
    T_w_o: np.ndarray = field(default_factory=lambda: np.eye(4))
    motion: Motion | None = None
    glossy: bool = False

    @property
    def dynamic(self) -> bool:
        return self.motion is not None

    def poses(self, times: np.ndarray) -> np.ndarray:
        """T_w_o at the given times (N,) -> (N, 4, 4)."""
        times = np.asarray(times, dtype=np.float64)
        if self.motion is None:
            return np.broadcast_to(self.T_w_o, times.shape + (4, 4)).copy()
        return np.asarray(self.motion(times), dtype=np.float64)


@dataclass
class Scene:
    """A renderable scene.

    Attributes:
        name: registry name; params: the parameter dataclass it was built from; seed: its seed.
        objects: the meshes; textures: name -> (S, S, 3) uint8 RGB.
        lights: used by the lit shading modes; ambient: ambient light level in [0, 1].
        background: RGB in [0, 1] drawn where there is no geometry (depth 0).
        default_trajectory: the camera path used when a sequence names none.
        fps: frame rate of the default trajectory (Hz).
    """

    name: str
    params: Any
    seed: int
    objects: list[SceneObject]
    textures: dict[str, np.ndarray]
    default_trajectory: TrajectoryFn
    lights: list[DirectionalLight] = field(default_factory=list)
    ambient: float = 0.35
    background: tuple[float, float, float] = (0.62, 0.75, 0.9)
    fps: float = 10.0

    def __post_init__(self) -> None:
        names = [o.name for o in self.objects]
        if len(set(names)) != len(names):
            raise ValueError(f"scene {self.name!r}: object names must be unique")
        missing = {o.texture for o in self.objects} - set(self.textures)
        if missing:
            raise ValueError(f"scene {self.name!r}: objects use unknown textures {sorted(missing)}")

    @property
    def n_faces(self) -> int:
        return sum(o.mesh.n_faces for o in self.objects)

    @property
    def has_dynamic(self) -> bool:
        return any(o.dynamic for o in self.objects)

    @property
    def has_glossy(self) -> bool:
        return any(o.glossy for o in self.objects)
