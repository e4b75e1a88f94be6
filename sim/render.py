"""Off-screen renderer: scene + OpenCV pose -> RGB, planar z-depth, labels (pyrender, headless).

Choices, all tested in ``tests/sim``:

* **No MSAA.** pyrender always draws into a 4x multisample framebuffer and resolves colour by
  averaging but depth by picking one sample, so silhouette pixels get a blended colour with an
  unblended depth. This renderer re-allocates pyrender's multisample buffers with 0 samples, so
  every pixel's colour, depth and label come from the single fragment that covers the pixel
  centre.
* **Intrinsics.** Our pixel centres are integers; OpenGL's window coordinates put pixel centres
  at ``i + 0.5``, and pyrender's ``IntrinsicsCamera`` maps ``u = fx X / Z + cx`` to window
  coordinates (its y flip cancels against the row flip on read-back). So pyrender gets
  ``cx + 0.5, cy + 0.5``.
* **Poses.** OpenCV ``T_w_c`` is converted to OpenGL once, by ``sim.conventions``.
* **Shading modes.**
    - ``flat``: unlit, colour = texture (exact brightness constancy; default).
    - ``lambertian``: exact Lambertian lighting, baked per vertex on the CPU
      (``ambient + sum_k I_k max(0, n . -d_k)``) and drawn unlit, so it is view independent.
    - ``specular``: pyrender's PBR shader with real lights; ``glossy`` objects are metallic and
      smooth (strongly view dependent). Note that pyrender's shader gives every surface a
      dielectric Fresnel term (F0 = 0.04), so rough surfaces are only nearly Lambertian here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from sim.camera import PinholeCamera
from sim.conventions import gl_pose_from_cv
from sim.gl import create_context, current_gl_strings, destroy_context, import_pyrender, select_platform
from sim.meshes import MeshData, concatenate, transform
from sim.scenes.base import DirectionalLight, Scene

Shading = Literal["flat", "lambertian", "specular"]
SHADINGS: tuple[str, ...] = ("flat", "lambertian", "specular")


@dataclass(frozen=True)
class Label:
    """What a label id in ``View.labels`` stands for (id 0 is "no geometry")."""

    name: str
    dynamic: bool
    glossy: bool
    objects: tuple[str, ...]


@dataclass
class View:
    """One rendered view.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float32 planar z in metres, 0 where there is no geometry.
        T_w_c: (4, 4) float64 camera-to-world, OpenCV camera frame.
        K: (3, 3) float64 intrinsics.
        labels: (H, W) int32 label ids (0 = no geometry, else ``1 + index`` into
            ``Renderer.labels``) or None when not requested.
    """

    rgb: np.ndarray
    depth: np.ndarray
    T_w_c: np.ndarray
    K: np.ndarray
    labels: np.ndarray | None = None

    @property
    def rgb_float(self) -> np.ndarray:
        """(H, W, 3) float32 in [0, 1]."""
        return self.rgb.astype(np.float32) / np.float32(255.0)


def _check_pose(T: np.ndarray, what: str) -> np.ndarray:
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{what} must be a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if (np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or abs(np.linalg.det(R) - 1) > 1e-6
            or np.any(T[3] != (0, 0, 0, 1))):
        raise ValueError(f"{what} must be a rigid transform (rotation with det +1, last row 0 0 0 1)")
    return T


def _light_pose(direction: np.ndarray) -> np.ndarray:
    """Pose whose -z axis points along ``direction`` (pyrender's light convention)."""
    z = -direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return T


def lambert_shade(normals_w: np.ndarray, lights: list[DirectionalLight], ambient: float) -> np.ndarray:
    """Lambertian irradiance factor per vertex: (V, 3) world normals -> (V, 3) RGB in [0, 1]."""
    shade = np.full((len(normals_w), 3), float(ambient))
    for light in lights:
        d = np.asarray(light.direction, dtype=np.float64)
        cos = np.clip(-(normals_w @ d) / np.linalg.norm(d), 0.0, None)
        shade += light.intensity * cos[:, None] * np.asarray(light.color)[None, :]
    return np.clip(shade, 0.0, 1.0)


def _single_sample_renderer_class() -> type:
    """pyrender's Renderer with its multisample framebuffer re-allocated with 0 samples."""
    from OpenGL import GL
    from pyrender.renderer import Renderer as PyrenderRenderer

    class SingleSampleRenderer(PyrenderRenderer):
        _single_sample_fb = None

        def _configure_main_framebuffer(self) -> None:
            super()._configure_main_framebuffer()
            if self._main_fb_ms == self._single_sample_fb:
                return
            w, h = self._main_fb_dims
            for rb, fmt in ((self._main_cb_ms, GL.GL_RGBA), (self._main_db_ms, GL.GL_DEPTH_COMPONENT24)):
                GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
                GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, 0, fmt, w, h)
            GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, 0)
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self._main_fb_ms)
            status = GL.glCheckFramebufferStatus(GL.GL_DRAW_FRAMEBUFFER)
            samples = int(GL.glGetIntegerv(GL.GL_SAMPLES))
            if status != GL.GL_FRAMEBUFFER_COMPLETE or samples != 0:
                raise RuntimeError(f"single-sample framebuffer failed (status {status}, samples {samples})")
            self._single_sample_fb = self._main_fb_ms

        def _sorted_mesh_nodes(self, scene: Any) -> list:
            # pyrender orders meshes by distance, ties in the order of a set (memory addresses), so
            # coplanar surfaces z-fought differently in every new renderer. Break ties by name.
            cam = scene.get_pose(scene.main_camera_node)[:3, 3]
            return sorted(scene.mesh_nodes, key=lambda n: (
                n.mesh.is_transparent, -float(np.linalg.norm(scene.get_pose(n)[:3, 3] - cam)), n.name or ""))

    return SingleSampleRenderer


class Renderer:
    """Renders one scene from arbitrary OpenCV poses at a fixed camera.

    Args:
        scene: the scene (``sim.scenes.build_scene``).
        camera: image size and intrinsics.
        shading: 'flat' (default), 'lambertian' or 'specular' (see module docstring).
        gl_platform: 'egl' or 'osmesa'; default from SIM_GL_PLATFORM / PYOPENGL_PLATFORM / 'egl'.
        znear, zfar: clipping planes in metres (24-bit depth: relative precision ~ z * 6e-8 / znear).

    Use as a context manager or call ``close()``; one GL context per renderer.
    """

    def __init__(self, scene: Scene, camera: PinholeCamera, shading: Shading = "flat",
                 gl_platform: str | None = None, znear: float = 0.1, zfar: float = 1000.0) -> None:
        if shading not in SHADINGS:
            raise ValueError(f"unknown shading {shading!r}; choose one of {SHADINGS}")
        if not 0 < znear < zfar:
            raise ValueError(f"need 0 < znear < zfar, got {znear}, {zfar}")
        self.scene, self.camera, self.shading = scene, camera, shading
        self.platform = select_platform(gl_platform)
        self._pr = import_pyrender(self.platform)  # after select_platform: PyOpenGL binds on import
        self._ctx = create_context(camera.width, camera.height, self.platform)
        self.gl_info = current_gl_strings()
        self._renderer = _single_sample_renderer_class()(camera.width, camera.height)
        self._scene = self._pr.Scene(bg_color=(*scene.background, 1.0),
                                     ambient_light=np.full(3, scene.ambient))
        cam = self._pr.IntrinsicsCamera(camera.fx, camera.fy, camera.cx + 0.5, camera.cy + 0.5,
                                        znear=znear, zfar=zfar)
        self._cam_node = self._scene.add(cam, pose=np.eye(4))
        self._textures = {
            key: self._pr.Texture(source=np.ascontiguousarray(img), source_channels="RGB",
                                  sampler=self._pr.Sampler())
            for key, img in scene.textures.items()
        }
        self.labels: list[Label] = []
        self._groups: list[dict[str, Any]] = []
        static: dict[tuple[str, bool], list] = {}
        for obj in scene.objects:
            if obj.dynamic:
                self._add_group(obj.name, [obj.mesh], obj.texture, obj.glossy, (obj.name,), obj)
            else:
                static.setdefault((obj.texture, obj.glossy), []).append(obj)
        for (tex, glossy), objs in static.items():
            meshes = [transform(o.mesh, o.T_w_o) for o in objs]
            self._add_group(f"static:{tex}{':glossy' if glossy else ''}", meshes, tex, glossy,
                            tuple(o.name for o in objs), None)
        self._light_nodes: list[Any] = []
        self._baked_lights: tuple | None = None

    # -- scene graph ---------------------------------------------------------------------------
    def _add_group(self, name: str, meshes: list[MeshData], texture: str, glossy: bool,
                   objects: tuple[str, ...], dynamic_obj: Any) -> None:
        self.labels.append(Label(name, dynamic_obj is not None, glossy, objects))
        group = {"mesh": concatenate(meshes), "texture": texture, "glossy": glossy,
                 "object": dynamic_obj, "node": None, "pose": np.eye(4), "shade_key": None,
                 "label": len(self.labels)}
        self._groups.append(group)
        if self.shading != "lambertian":
            self._set_group_mesh(group, None)

    def _material(self, texture: str, glossy: bool) -> Any:
        pr = self._pr
        if self.shading == "specular" and glossy:
            return pr.MetallicRoughnessMaterial(baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.8,
                                                roughnessFactor=0.25,
                                                baseColorTexture=self._textures[texture])
        return pr.MetallicRoughnessMaterial(baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0,
                                            roughnessFactor=1.0, baseColorTexture=self._textures[texture])

    def _set_group_mesh(self, group: dict[str, Any], colors: np.ndarray | None) -> None:
        m: MeshData = group["mesh"]
        prim = self._pr.Primitive(
            positions=m.vertices.astype(np.float32), normals=m.normals.astype(np.float32),
            texcoord_0=m.uv.astype(np.float32), indices=m.faces.astype(np.uint32),
            color_0=None if colors is None else np.column_stack([colors, np.ones(len(colors))]).astype(np.float32),
            material=self._material(group["texture"], group["glossy"]))
        if group["node"] is not None:
            self._scene.remove_node(group["node"])
        # A stable name gives a stable draw order (SingleSampleRenderer._sorted_mesh_nodes).
        name = f"group{group['label']:06d}"
        group["node"] = self._scene.add(self._pr.Mesh([prim]), pose=group["pose"], name=name)

    def _update(self, time: float, lights: list[DirectionalLight]) -> None:
        for group in self._groups:
            if group["object"] is not None:
                group["pose"] = group["object"].poses(np.array([time]))[0]
            if self.shading == "lambertian":
                R = group["pose"][:3, :3]
                key = (tuple(lights), R.tobytes())
                if key != group["shade_key"]:
                    normals_w = group["mesh"].normals @ R.T
                    self._set_group_mesh(group, lambert_shade(normals_w, lights, self.scene.ambient))
                    group["shade_key"] = key
            if group["node"] is not None:
                self._scene.set_pose(group["node"], group["pose"])
        if self.shading == "specular" and tuple(lights) != self._baked_lights:
            for node in self._light_nodes:
                self._scene.remove_node(node)
            self._light_nodes = [
                self._scene.add(self._pr.DirectionalLight(color=np.asarray(l.color),
                                                          intensity=np.pi * l.intensity),
                                pose=_light_pose(np.asarray(l.direction, dtype=np.float64)))
                for l in lights
            ]
            self._baked_lights = tuple(lights)

    # -- drawing -------------------------------------------------------------------------------
    def _draw(self, flags: int, seg_map: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        RF = self._pr.RenderFlags
        self._ctx.make_current()
        self._renderer.viewport_width = self.camera.width
        self._renderer.viewport_height = self.camera.height
        flags |= RF.SKIP_CULL_FACES
        if self._ctx.supports_framebuffers():
            color, depth = self._renderer.render(self._scene, flags | RF.OFFSCREEN, seg_map)
        else:
            self._renderer.render(self._scene, flags, seg_map)
            depth = self._renderer.read_depth_buf()
            color = self._renderer.read_color_buf()
        return np.ascontiguousarray(color), np.ascontiguousarray(depth, dtype=np.float32)

    def render(self, T_w_c: np.ndarray, time: float = 0.0,
               lights: list[DirectionalLight] | None = None, labels: bool = False) -> View:
        """Render from camera pose ``T_w_c`` (4, 4, OpenCV) at ``time`` (s; moves dynamic objects).

        ``lights`` overrides the scene's lights (lit modes only). ``labels=True`` adds a second,
        segmentation pass giving per-pixel label ids (``View.labels``).
        """
        T_w_c = _check_pose(T_w_c, "T_w_c")
        if lights is not None and self.shading == "flat":
            raise ValueError("lights have no effect with shading='flat'; use 'lambertian' or 'specular'")
        self._update(float(time), list(self.scene.lights if lights is None else lights))
        self._scene.set_pose(self._cam_node, gl_pose_from_cv(T_w_c))
        RF = self._pr.RenderFlags
        flags = RF.FLAT if self.shading in ("flat", "lambertian") else RF.NONE
        rgb, depth = self._draw(flags)
        label_img = None
        if labels:
            seg_map = {g["node"]: np.array([g["label"] % 256, g["label"] // 256, 0]) for g in self._groups}
            seg, _ = self._draw(RF.SEG, seg_map)
            label_img = seg[..., 0].astype(np.int32) + 256 * seg[..., 1].astype(np.int32)
        return View(rgb, depth, T_w_c.copy(), self.camera.K, label_img)

    def close(self) -> None:
        """Free GL resources and the context (idempotent)."""
        if getattr(self, "_ctx", None) is not None:
            self._ctx.make_current()
            self._renderer.delete()
            destroy_context(self._ctx, self.platform)
            self._ctx = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: GL may already be gone
            pass

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
