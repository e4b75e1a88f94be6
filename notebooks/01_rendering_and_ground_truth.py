# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 1. Rendering a scene and its ground truth
#
# DOC (Zhang et al., ICRA 2021) corrects the relative pose between two frames by minimising a
# photometric error.  To study it without a real dataset, the `sim` package renders textured 3-D
# scenes off-screen, and because the scene is known exactly every frame comes with **exact**
# ground truth: planar depth, camera pose, intrinsics, which pixels belong to moving objects, which
# pixels are hidden in the previous frame, and where each pixel moves (optical flow).
#
# This lesson renders a short drive down the `street` scene, looks at every ground-truth channel,
# and then checks the camera conventions by hand: OpenCV vs OpenGL camera frames, and a 3-D point
# projected through `K` and `T_w_c` onto the image.
#
# The first cell holds the parameters; the defaults are small so that the notebook runs in seconds.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SCENE = "street"      # one of sim.scenes.list_scenes(): boxes, plane, room, street
SIZE = (208, 64)      # (W, H) in pixels
FRAMES = 6            # number of rendered frames
SEED = 0              # seeds the scene, its trajectory and any nuisance
N_MOVING_CARS = 2     # street only: cars driving on their own trajectories
TEXTURE_SIZE = 256    # pixels per texture side (smaller builds the scene faster)

# %%

import matplotlib.pyplot as plt
import numpy as np

from docvo.viz.figures import show_figure as show
from sim.conventions import GL_FROM_CV, gl_pose_from_cv
from sim.scenes import build_scene
from sim.sequence import generate_sequence


# %% [markdown]
# ## Rendering
#
# `build_scene` makes a procedural, seeded scene; `generate_sequence` renders it along the scene's
# default camera trajectory (here: driving in the right lane at 1 m per frame, 10 frames per
# second) and returns an in-memory `Sequence`.  The same seed gives bit-identical images.

# %%
params = {"n_moving_cars": N_MOVING_CARS, "texture_size": TEXTURE_SIZE} if SCENE == "street" else {}
scene = build_scene(SCENE, SEED, **params)
seq = generate_sequence(scene, FRAMES, SIZE, SEED, progress=False)
W, H = seq.size
K = seq.K
print(f"{len(seq)} frames of {W}x{H}, {scene.n_faces} triangles, stereo baseline {seq.baseline} m")
print("GL renderer:", seq.meta["gl"]["renderer"])
print("K =\n", K)

# %%
fig, axes = plt.subplots(FRAMES, 1, figsize=(6, 1.1 * FRAMES))
for i, ax in enumerate(np.atleast_1d(axes)):
    ax.imshow(seq.image(i))
    ax.set_axis_off()
    ax.set_title(f"frame {i}", fontsize=8)
show(fig)

# %% [markdown]
# ## Intrinsics and depth
#
# The camera is an undistorted pinhole with
# $$K = \begin{pmatrix} f_x & 0 & c_x \\ 0 & f_y & c_y \\ 0 & 0 & 1 \end{pmatrix},\qquad
# u = f_x \frac{X}{Z} + c_x,\quad v = f_y \frac{Y}{Z} + c_y ,$$
# with $f_x = f_y = 0.58\,W$ (KITTI-like) and the principal point at the image centre
# $c_x = (W-1)/2$, $c_y = (H-1)/2$: integer pixel coordinates are pixel **centres**.
#
# Depth is **planar** $z$ (distance along the optical axis, not along the ray), in metres; $0$ means
# "no geometry" (the sky).  Back-projection is then simply
# $X = D(u, v)\, K^{-1} (u, v, 1)^\top$.

# %%
i = 1
depth = seq.depth(i)
fig, ax = plt.subplots(1, 2, figsize=(11, 2))
ax[0].imshow(seq.image(i))
ax[0].set_title(f"image {i}")
im = ax[1].imshow(np.ma.masked_equal(depth, 0), cmap="magma_r", vmax=np.percentile(depth[depth > 0], 95))
ax[1].set_title("planar depth (m); sky (0) left blank")
fig.colorbar(im, ax=ax[1], fraction=0.025)
for a in ax:
    a.set_axis_off()
show(fig)
print(f"depth: {np.mean(depth > 0):.0%} of the pixels have geometry, from {depth[depth > 0].min():.2f} m to {depth.max():.1f} m")

# %% [markdown]
# ## Poses
#
# Poses are camera-to-world $T_{w,c}$ (4x4): a point in camera coordinates maps to the world with
# $p_w = T_{w,c}\, p_c$.  The sequence is re-based so that the first camera is the world origin
# (KITTI's convention).  The relative pose DOC corrects is the paper's $T_i^{i-1}$,
# here `T_prev_cur` $= T_{w,i-1}^{-1} T_{w,i}$: it maps points of frame $i$ into frame $i-1$, and
# the trajectory is chained as $T_{w,i} = T_{w,i-1}\, T_{i-1,i}$.

# %%
P = seq.poses
T_prev_cur = np.linalg.inv(P[0]) @ P[1]
np.set_printoptions(precision=4, suppress=True)
print("T_w_c of frame 1:\n", P[1])
print("camera moved", np.linalg.norm(T_prev_cur[:3, 3]).round(3), "m between frames 0 and 1, mostly along z (forward)")
chained = P[0].copy()
for k in range(1, FRAMES):
    chained = chained @ (np.linalg.inv(P[k - 1]) @ P[k])
print("chaining the relative poses reproduces the last pose:", np.allclose(chained, P[-1]))

fig, ax = plt.subplots(figsize=(3, 3))
ax.plot(P[:, 0, 3], P[:, 2, 3], "o-")
ax.set(xlabel="x (m, right)", ylabel="z (m, forward)", title="top view of the camera path", aspect="equal")
show(fig)

# %% [markdown]
# ## Masks and flow
#
# Per frame the renderer gives
# * the **dynamic** mask: pixels of moving objects (the cars), which violate the static-scene
#   assumption of the warp;
# * the **explainable** mask: static, Lambertian pixels with geometry, i.e. the pixels a rigid warp
#   *can* explain; DOC's explainability mask $M_e$ is a network's estimate of it;
#
# and per consecutive pair $(i-1, i)$, for the pixels of frame $i$,
# * the **occlusion** mask: the surface point is in front of the previous camera and inside its
#   image, but hidden there behind other geometry;
# * the **flow** $(u'-u,\, v'-v)$: where pixel $(u, v)$ of frame $i$ lands in frame $i-1$ (moving
#   objects moved with their own motion).

# %%
i = FRAMES - 1
flow = seq.flow(i)
fig, ax = plt.subplots(3, 2, figsize=(11, 4.6))
panels = [
    (seq.image(i), f"image {i}", None),
    (seq.dynamic_mask(i), f"dynamic ({seq.dynamic_mask(i).sum()} px)", "gray"),
    (seq.explainable_mask(i), f"explainable ({seq.explainable_mask(i).mean():.0%})", "gray"),
    (seq.occlusion(i), f"occluded in frame {i - 1} ({seq.occlusion(i).sum()} px)", "gray"),
    (flow[..., 0], "flow u' - u (px)", "coolwarm"),
    (flow[..., 1], "flow v' - v (px)", "coolwarm"),
]
for a, (img, title, cmap) in zip(ax.ravel(), panels):
    if cmap == "coolwarm":
        lim = np.nanpercentile(np.abs(img), 98)
        a.imshow(img, cmap=cmap, vmin=-lim, vmax=lim)
    else:
        a.imshow(img, cmap=cmap)
    a.set_title(title, fontsize=9)
    a.set_axis_off()
show(fig)

# %% [markdown]
# Under forward motion the flow points *towards* the image centre (a pixel of the current frame
# was nearer the centre in the previous frame), it is largest at near geometry, and NaN on the sky.
# A moving car's flow differs from the static background at the same depth: its own motion adds in.

# %% [markdown]
# ## Camera conventions: OpenCV vs OpenGL
#
# docvo uses the **OpenCV** camera frame everywhere: $x$ right, $y$ down, $z$ forward (the viewing
# direction).  pyrender, like OpenGL, uses $x$ right, $y$ up, $z$ *backward* (the camera looks down
# $-z$).  Both are right-handed and differ by a rotation of $\pi$ about $x$:
# $$p_{gl} = D\, p_{cv}, \qquad D = \operatorname{diag}(1, -1, -1, 1) = D^{-1},$$
# so a camera-to-world pose converts as
# $$T_{w,cv} = T_{w,gl}\, D \qquad\text{and}\qquad T_{w,gl} = T_{w,cv}\, D .$$
# `sim` makes this conversion exactly once (`sim.conventions`), right before handing a pose to
# pyrender; everything the renderer returns is in OpenCV convention.

# %%
def draw_frame(ax, R, origin, labels, title):
    colors = ("tab:red", "tab:green", "tab:blue")
    for k in range(3):
        d = R[:, k]
        ax.quiver(*origin, *d, color=colors[k], arrow_length_ratio=0.15, lw=2)
        ax.text(*(origin + 1.15 * d), labels[k], color=colors[k], fontsize=10)
    # the viewing direction and a little image plane at z_cv = +0.8
    ax.quiver(*origin, 0, 1.6, 0, color="k", lw=1, ls="--", arrow_length_ratio=0.08)
    corners = np.array([[-0.4, 1.0, -0.25], [0.4, 1.0, -0.25], [0.4, 1.0, 0.25], [-0.4, 1.0, 0.25], [-0.4, 1.0, -0.25]])
    ax.plot(corners[:, 0], corners[:, 1], corners[:, 2], color="gray")
    ax.text(0, 1.7, 0, "looks here", fontsize=8)
    ax.set(xlim=(-1, 1), ylim=(-0.5, 1.8), zlim=(-1, 1), title=title)
    ax.set_xticks([]); ax.set_yticks([]); ax.set_zticks([])
    ax.view_init(elev=18, azim=-60)


# Draw in a plotting world with z up and the camera looking along +y (the world's "north").
# OpenCV camera axes in that world: x right = +X, y down = -Z, z forward = +Y.
R_world_cv = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)
R_world_gl = R_world_cv @ GL_FROM_CV[:3, :3]  # T_w_gl = T_w_cv @ D (rotation part)
fig = plt.figure(figsize=(9, 4))
a = fig.add_subplot(1, 2, 1, projection="3d")
draw_frame(a, R_world_cv, np.zeros(3), ("x (right)", "y (down)", "z (forward)"), "OpenCV / docvo")
b = fig.add_subplot(1, 2, 2, projection="3d")
draw_frame(b, R_world_gl, np.zeros(3), ("x (right)", "y (up)", "z (backward)"), "OpenGL / pyrender")
show(fig)

# %% [markdown]
# The same camera, the same viewing direction (dashed), two sets of axes.  Checking the
# conversion numerically: a point 5 m in front of the camera has $z = +5$ in OpenCV coordinates and
# $z = -5$ in OpenGL coordinates, and both poses put it at the same world position.

# %%
T_w_cv = P[1]
T_w_gl = gl_pose_from_cv(T_w_cv)
p_cv = np.array([0.3, -0.2, 5.0, 1.0])   # right, a bit up, 5 m ahead
p_gl = GL_FROM_CV @ p_cv
print("p_cv =", p_cv[:3], " p_gl =", p_gl[:3])
print("same world point:", np.allclose(T_w_cv @ p_cv, T_w_gl @ p_gl))
print("T_cv = T_gl @ D:", np.allclose(T_w_cv, T_w_gl @ GL_FROM_CV), "  D is its own inverse:", np.allclose(GL_FROM_CV @ GL_FROM_CV, np.eye(4)))

# %% [markdown]
# ## A 3-D point projected through $K$ and $T_{w,c}$
#
# Take a known point of the scene: a point on the axis of a street pole, 1.2 m above its foot, in
# scene-world coordinates
# from the scene description.  Sequence poses are re-based to the first camera, and the scene-world
# pose of that camera is kept in the metadata, so $T_{scene,c_i} = T_{scene,c_0}\, T_{w,c_i}$.  The
# point in camera $i$ is $p_c = T_{scene,c_i}^{-1} p_{scene}$ and its pixel is
# $(u, v) = (f_x X/Z + c_x,\ f_y Y/Z + c_y)$.  If the conventions are right, the rendered depth
# there equals $Z$ minus the pole's radius (8 cm), and the pixel shows the pole.

# %%
T_scene_first = np.array(seq.meta["T_scene_first"])
if SCENE == "street":
    def in_view(p_scene):
        for Pi in P:
            x, y, z = (np.linalg.inv(T_scene_first @ Pi) @ p_scene)[:3]
            if not (z > 0 and 0 <= K[0, 0] * x / z + K[0, 2] <= W - 1 and 0 <= K[1, 1] * y / z + K[1, 2] <= H - 1):
                return False
        return True

    # the first pole whose axis point 1.2 m above its foot stays in view in every frame
    candidates = [o.T_w_o @ np.array([0.0, 0.0, 1.2, 1.0]) for o in scene.objects if o.name.startswith("pole")]
    p_scene = next((c for c in candidates if in_view(c)), candidates[0])
else:  # any scene: the surface point seen at the image centre of frame 0
    d0 = seq.depth(0)[H // 2, W // 2]
    p_scene = T_scene_first @ np.array([0.0, 0.0, d0, 1.0]) if d0 > 0 else T_scene_first @ np.array([0, 0, 3.0, 1])

rows = []
for i in range(FRAMES):
    p_c = np.linalg.inv(T_scene_first @ P[i]) @ p_scene
    u, v_ = K[0, 0] * p_c[0] / p_c[2] + K[0, 2], K[1, 1] * p_c[1] / p_c[2] + K[1, 2]
    inside = p_c[2] > 0 and -0.5 <= u < W - 0.5 and -0.5 <= v_ < H - 0.5
    d = seq.depth(i)[int(round(v_)), int(round(u))] if inside else np.nan
    rows.append((i, p_c[2], u, v_, d))
    print(f"frame {i}: Z = {p_c[2]:6.2f} m  ->  (u, v) = ({u:6.1f}, {v_:5.1f})   rendered depth there: {d:6.2f} m")

fig, axes = plt.subplots(1, 2, figsize=(11, 1.9))
for a, (i, Z, u, v_, d) in zip(axes, [rows[0], rows[-1]]):
    a.imshow(seq.image(i))
    a.plot(u, v_, "o", mfc="none", mec="yellow", ms=12, mew=2)
    a.set_title(f"frame {i}: projected point at ({u:.1f}, {v_:.1f}), Z = {Z:.2f} m", fontsize=9)
    a.set_axis_off()
show(fig)

# %% [markdown]
# The rendered depth at the projected pixel matches $Z$ (to the pole's radius and the pixel
# rounding), and the circle sits on the pole as the camera approaches it.  Had we forgotten the
# $D$ flip, the point would be *behind* the camera ($Z < 0$) or mirrored vertically.
#
# The same check, done for every pixel at once, is the ground-truth flow: back-project frame $i$
# with its depth, move to frame $i-1$ with `T_prev_cur`, project with $K$.  For the static pixels
# it must reproduce the renderer's flow:

# %%
from docvo.geometry.camera import backproject

i = 1
pts = backproject(torch.from_numpy(seq.depth(i))[None].double(), torch.from_numpy(K)[None]).numpy()[0]  # (H, W, 3)
T = np.linalg.inv(P[i - 1]) @ P[i]
q = pts @ T[:3, :3].T + T[:3, 3]
uv = (q @ K.T)[..., :2] / q[..., 2:3]
grid_u, grid_v = np.meshgrid(np.arange(W), np.arange(H))
mine = uv - np.stack([grid_u, grid_v], -1)
static = (seq.depth(i) > 0) & ~seq.dynamic_mask(i)
err = np.abs(mine - seq.flow(i))[static].max()
print(f"largest difference to the renderer's flow on static pixels: {err:.2e} px")
assert err < 1e-3

# %% [markdown]
# **Summary.** One call renders images, planar depth, poses (OpenCV, camera-to-world, first frame
# the origin), intrinsics, dynamic / explainable / occlusion masks and flow.  All later lessons use
# these as exact ground truth: lesson 2 warps images with them, lesson 3 measures DOC's masks
# against them.

# %% [markdown]
# **Try it.** Set `N_MOVING_CARS = 0` in the first cell and rerun the notebook.  Expected: the
# dynamic mask is empty on every frame, and the explainable mask is exactly `depth > 0` (with flat
# shading only moving and glossy surfaces are unexplainable, and there are none left).  Then set
# `SEED = 1`: another street and another drive, while running the same seed twice gives the same
# images byte for byte (rendering is deterministic; `tests/sim` checks it).
