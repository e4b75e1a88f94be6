"""Renderer properties: exact depth, pixel/pose conventions, no MSAA at silhouettes,
determinism, input errors."""

from __future__ import annotations

import numpy as np
import pytest

from sim import meshes, trajectories
from sim.camera import PinholeCamera
from sim.render import Renderer
from sim.scenes import build_scene
from sim.scenes.base import Scene, SceneObject
from sim.scenes.plane import plane_pose

pytestmark = pytest.mark.gl


def constant_texture(rgb: tuple[int, int, int], size: int = 8) -> np.ndarray:
    return np.broadcast_to(np.array(rgb, np.uint8), (size, size, 3)).copy()


def make_scene(objects: list[SceneObject], textures: dict[str, np.ndarray],
               background: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> Scene:
    """A scene from explicit objects (no default trajectory)."""
    def no_trajectory(n: int) -> np.ndarray:
        raise AssertionError("test scene has no trajectory")

    return Scene("test", None, 0, objects, textures, no_trajectory, background=background)


def pose(R: np.ndarray | None = None, t: tuple[float, float, float] = (0, 0, 0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = t
    return T


def _render(scene, camera, T_w_c, **kw):
    from sim.render import Renderer

    with Renderer(scene, camera, **kw) as r:
        return r.render(T_w_c, labels=True)


def test_plane_depth_matches_analytic_z_depth():
    """A plane at a known, oblique pose renders to the analytic planar z-depth (rel. err < 1e-4)."""
    params = dict(distance=6.0, yaw_deg=35.0, size=60.0)
    scene = build_scene("plane", 0, **params)
    cam = PinholeCamera(96, 64, 70.0, 66.0, 50.3, 30.7)
    T_w_c = trajectories.look_at(np.array([0.3, -0.2, 0.5]), np.array([6.0, 1.0, 0.0]))
    view = _render(scene, cam, T_w_c)
    # plane: n_w . x = d_w, with n_w the object's z axis
    T_w_o = plane_pose(scene.params)
    n_w, p_w = T_w_o[:3, 2], T_w_o[:3, 3]
    R, c = T_w_c[:3, :3], T_w_c[:3, 3]
    u, v = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
    rays = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u, float)], -1)
    z = (n_w @ (p_w - c)) / (rays @ (R.T @ n_w))
    assert np.all(view.depth > 0), "the plane covers the whole image"
    rel = np.abs(view.depth - z) / z
    assert rel.max() < 1e-4, f"max relative depth error {rel.max():.2e}"


def test_point_projects_where_it_is_drawn():
    """A camera-facing square centred at a known 3-D point covers exactly the pixels whose
    centres fall inside its projection through K and T_w_c (pins cx/cy half-pixel handling,
    the y flip and the OpenGL->OpenCV pose conversion)."""
    cam = PinholeCamera(80, 60, 60.0, 75.0, 37.3, 33.2)
    T_w_c = trajectories.look_at(np.array([1.0, 2.0, 1.5]), np.array([7.0, -3.0, 0.5]))
    centre_c = np.array([0.71, -0.43, 5.0])        # asymmetric: a mirrored axis would show
    half = 0.37
    T_w_o = T_w_c @ pose(None, tuple(centre_c))
    scene = make_scene([SceneObject("sq", meshes.quad(2 * half, 2 * half), "white", T_w_o)],
                       {"white": constant_texture((255, 255, 255))})
    view = _render(scene, cam, T_w_c)
    # the 3-D centre projected through K and T_w_c (world -> camera -> pixels)
    p_w = T_w_c @ np.append(centre_c, 1.0)
    p_c = np.linalg.inv(view.T_w_c) @ p_w
    u_c, v_c = cam.fx * p_c[0] / p_c[2] + cam.cx, cam.fy * p_c[1] / p_c[2] + cam.cy
    du, dv = cam.fx * half / p_c[2], cam.fy * half / p_c[2]
    vs, us = np.nonzero(view.depth > 0)
    assert (us.min(), us.max()) == (int(np.ceil(u_c - du)), int(np.floor(u_c + du)))
    assert (vs.min(), vs.max()) == (int(np.ceil(v_c - dv)), int(np.floor(v_c + dv)))
    assert np.allclose(view.depth[vs, us], 5.0, rtol=1e-5)


def test_silhouettes_are_not_multisampled():
    """No MSAA: at silhouettes every pixel is exactly the object's or the background's colour,
    and it is the object's colour exactly where depth > 0 (colour and depth agree)."""
    cam = PinholeCamera.default(64, 48)
    R = trajectories.rotation_xyz(0.4, 0.3, 0.7)
    scene = make_scene([SceneObject("box", meshes.box((1.0, 1.2, 0.8)), "red", pose(R, (0, 0, 4)))],
                       {"red": constant_texture((200, 30, 10))}, background=(0.0, 0.0, 1.0))
    view = _render(scene, cam, np.eye(4))
    fg = np.all(view.rgb == (200, 30, 10), axis=-1)
    bg = np.all(view.rgb == (0, 0, 255), axis=-1)
    assert fg.sum() > 100 and np.all(fg | bg)
    assert np.array_equal(fg, view.depth > 0)
    assert np.array_equal(fg, view.labels > 0)


def test_rendering_is_deterministic():
    """Two renderers, same scene and seed: bit-identical colour, depth and labels."""
    cam = PinholeCamera.default(96, 32)
    views = []
    for _ in range(2):
        scene = build_scene("boxes", 3, n_moving=1, texture_size=64)
        views.append(_render(scene, cam, scene.default_trajectory(2)[1], shading="lambertian"))
    a, b = views
    assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
    assert np.array_equal(a.labels, b.labels)


def test_street_renders_are_bit_identical_across_renderers():
    """A street, where coplanar surfaces touch (road, markings, kerbs), rendered by two renderers:
    every frame bit-identical.  pyrender draws equally distant meshes in set order (memory
    addresses), which made single z-fought pixels differ (frames 5 and 23 of this drive) until the
    draw order was made stable."""
    scene = build_scene("street", 0)
    poses = scene.default_trajectory(30)
    cam = PinholeCamera.default(208, 64)
    runs = []
    for _ in range(2):
        with Renderer(scene, cam) as r:
            runs.append([r.render(p).rgb.copy() for p in poses])
    assert [i for i in range(30) if not np.array_equal(runs[0][i], runs[1][i])] == []


@pytest.mark.parametrize("shading", ["flat", "lambertian", "specular"])
def test_shading_modes_render_texture(shading):
    """Each shading mode draws textured, non-constant images with geometry everywhere."""
    scene = build_scene("boxes", 0, texture_size=64)
    view = _render(scene, PinholeCamera.default(64, 24), scene.default_trajectory(1)[0], shading=shading)
    assert view.rgb.std() > 10 and np.all(view.depth > 0)


def test_lambertian_shading_darkens_faces_turned_from_the_light():
    """Baked Lambertian: a face lit head-on is brighter than the same texture seen unlit."""
    from sim.render import lambert_shade
    from sim.scenes.base import DirectionalLight

    light = DirectionalLight((0.0, 0.0, -1.0), 0.5)
    shade = lambert_shade(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]), [light], 0.3)
    assert np.allclose(shade[:, 0], [0.8, 0.3, 0.3])


def test_bad_inputs_raise():
    from sim.render import Renderer

    scene = build_scene("plane", 0, texture_size=16)
    with pytest.raises(ValueError, match="unknown shading"):
        Renderer(scene, PinholeCamera.default(8, 8), shading="phong")
    with Renderer(scene, PinholeCamera.default(8, 8)) as r:
        with pytest.raises(ValueError, match="rigid"):
            r.render(np.diag([1.0, 2.0, 1.0, 1.0]))
        with pytest.raises(ValueError, match="lights have no effect"):
            r.render(np.eye(4), lights=[])
