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
# # 7. Real data: TUM RGB-D and EuRoC MAV layouts, timestamps and evaluation
#
# Real datasets differ from a renderer's output in three ways that matter to visual odometry:
#
# * **clocks**: colour, depth and ground truth come from different sensors at different rates, so
#   frames must be *associated* by timestamp (TUM: colour 30 Hz, depth 30 Hz, motion capture
#   100 Hz; EuRoC: camera 20 Hz, ground truth 200 Hz);
# * **frames**: the ground truth may be the pose of another body (EuRoC's IMU), related to the
#   camera by a fixed calibration $T_{b,c}$, so $T_{w,c} = T_{w,b}\,T_{b,c}$;
# * **lenses**: images are distorted and must be undistorted before a pinhole warp.
#
# This lesson writes an analytic corridor in both datasets' on-disk layouts
# (`docvo.testing.dataset_layouts`), reads it back with the same loaders a real download would
# use, runs DOC and evaluates against the dataset's own ground-truth file.  With a real download,
# point `TumRgbdSequence` / `EurocSequence` (or `docvo run DIR`) at its directory instead.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (128, 48)   # (W, H)
FRAMES = 16
SEED = 0

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial.transform import Rotation

from docvo.correction.config import DOCConfig
from docvo.data.euroc import EurocSequence
from docvo.data.trajectory_files import read_tum, write_tum
from docvo.data.tum_rgbd import TumRgbdSequence
from docvo.metrics.association import associate_timestamps
from docvo.metrics.trajectory import default_segment_lengths, evaluate
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import write_euroc, write_tum_rgbd
from docvo.viz.figures import show_figure as show
from docvo.vo.depth_sources import DirectoryDepth, GroundTruthDepth
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise

work = Path(tempfile.mkdtemp(prefix="docvo_lesson7_"))
corridor = corridor_sequence(FRAMES, SIZE, seed=SEED)

# %% [markdown]
# ## TUM RGB-D: three clocks
#
# A TUM sequence lists its colour and depth images with their timestamps (`rgb.txt`,
# `depth.txt`) and gives the motion-capture trajectory in TUM format (`groundtruth.txt`:
# `timestamp tx ty tz qx qy qz qw`, the colour camera's optical centre in the mocap world).  Here
# the depth images arrive 4 ms after the colour ones, one colour frame has no depth image, and the
# ground truth holds a wrong "decoy" pose 15 ms after every frame: a loader that paired lines
# instead of times would take them.  TUM's `associate.py` pairs each colour image with the nearest
# depth image and pose within 0.02 s; so does `TumRgbdSequence`.

# %%
world = np.eye(4)
world[:3, 3] = [1.0, -2.0, 0.5]  # the mocap world is not the first camera
made = write_tum_rgbd(corridor, work / "rgbd_dataset_lesson", without_depth=(5,), world_from_first=world)
print((work / "rgbd_dataset_lesson" / "rgb.txt").read_text().splitlines()[2:5])
print((work / "rgbd_dataset_lesson" / "groundtruth.txt").read_text().splitlines()[:3])

tum = TumRgbdSequence(work / "rgbd_dataset_lesson")
print(f"{len(tum)} of {FRAMES} colour frames kept ({tum.meta})")
fig, ax = plt.subplots(1, 2, figsize=(9, 2))
ax[0].imshow(tum.image(0))
ax[0].set_title("frame 0, colour")
im = ax[1].imshow(tum.depth(0), cmap="viridis")
ax[1].set_title("depth (m), 5000 units a metre in the PNG")
fig.colorbar(im, ax=ax[1])
for a in ax:
    a.axis("off")
show(fig)

# The loader's poses are the non-decoy ones, re-based so that the first kept frame is the identity.
kept = made["kept"]
want = np.linalg.inv(corridor.poses[kept[0]]) @ corridor.poses[kept]
print(f"largest pose difference to the corridor's: {np.abs(tum.poses - want).max():.1e}")
assert np.allclose(tum.poses, want, atol=1e-9)

# %% [markdown]
# ## DOC on it, evaluated against `groundtruth.txt` by timestamp
#
# The estimate is written as a TUM file with the frames' own timestamps, then paired with the
# dataset's ground truth (decoys included) by nearest timestamp, as `evo` and `docvo eval` do.

# %%
init = NoisyGroundTruthPoses(tum.poses, PoseNoise(0.05, 0.15, 0.02), seed=SEED)
runs = {m: run_sequence(tum, m, GroundTruthDepth(tum), init, DOCConfig(), progress=False) for m in ("none", "doc")}
t_gt, T_gt = read_tum(work / "rgbd_dataset_lesson" / "groundtruth.txt")
lengths = default_segment_lengths(tum.poses)
for m, r in runs.items():
    write_tum(work / f"estimate_{m}.tum.txt", tum.times, r.poses)
    t_est, T_est = read_tum(work / f"estimate_{m}.tum.txt")
    i_gt, i_est = associate_timestamps(t_gt, t_est)
    result = evaluate(T_gt[i_gt], T_est[i_est], lengths)
    print(f"{m:4s}: {i_gt.size} pairs, RTE {result.rte_percent:.2f} %, ATE {result.ate.rmse:.3f} m (lengths {lengths})")

# %% [markdown]
# ## EuRoC MAV: body and camera
#
# EuRoC's ground truth is the pose of the IMU body $b$, at 200 Hz; the camera sits at the fixed
# $T_{b,c}$ (`T_BS` in `cam0/sensor.yaml`).  Frames are taken between two ground-truth samples,
# so `EurocSequence` interpolates the body pose at each frame's time (positions linearly, rotations by
# slerp) and then moves it to the camera.  The lesson's body sits 6 cm beside the camera, rotated by
# 86 degrees about its optical axis, as a camera mounted sideways on a drone's frame would be.

# %%
T_b_c = np.eye(4)
T_b_c[:3, :3] = Rotation.from_rotvec([0.02, -0.03, 1.5]).as_matrix()
T_b_c[:3, 3] = [-0.02, 0.06, 0.01]
made_e = write_euroc(corridor, work / "MH_lesson", T_b_c=T_b_c)
print((work / "MH_lesson/mav0/cam0/sensor.yaml").read_text().splitlines()[2:6])
euroc = EurocSequence(work / "MH_lesson")
print(f"{len(euroc)} frames inside the ground truth's span (it starts at frame 1); {euroc.meta}")

# Body poses used as if they were the camera's would be wrong by the lever arm and the rotation:
body = np.linalg.inv(corridor.poses[1] @ np.linalg.inv(T_b_c)) @ (corridor.poses[1:] @ np.linalg.inv(T_b_c))
cam = np.linalg.inv(corridor.poses[1]) @ corridor.poses[1:]
print(f"camera poses recovered to {np.abs(euroc.poses - cam).max():.1e}; "
      f"taking the body's instead would be {np.abs(body[:, :3, 3] - cam[:, :3, 3]).max():.2f} m off")

# %% [markdown]
# ## Lenses
#
# EuRoC's cameras (and TUM's Freiburg 1 and 2) have radial-tangential distortion: a ray at
# normalised $(x, y)$, $r^2 = x^2 + y^2$, lands at
# $x_d = x(1 + k_1 r^2 + k_2 r^4) + 2 p_1 x y + p_2 (r^2 + 2x^2)$ (and likewise $y_d$).  The loaders
# resample every image so that pixel $(u, v)$ of the result shows the ray of the pinhole $K$ (depth
# with nearest-neighbour, so depths are never blended).  How far each pixel is fetched from, for
# EuRoC-like coefficients (the analytic corridor is an ideal pinhole camera, so it was written
# without distortion above):

# %%
from docvo.data.undistortion import Undistorter

und = Undistorter(corridor.K, (-0.28, 0.07, 2e-4, 2e-5), SIZE)
v, u = np.mgrid[0:SIZE[1], 0:SIZE[0]]
shift = np.hypot(und.maps[0] - u, und.maps[1] - v)
fig, ax = plt.subplots(figsize=(5, 2))
im = ax.imshow(shift, cmap="magma")
ax.set_title("undistortion: pixels fetched this far (px)")
ax.axis("off")
fig.colorbar(im, ax=ax)
show(fig)
print(f"centre {shift[SIZE[1] // 2, SIZE[0] // 2]:.2f} px, corner {shift[0, 0]:.1f} px")

# %% [markdown]
# ## DOC on the EuRoC layout
#
# EuRoC has no depth.  With a trained Depth-CNN use `--depth network`; here the corridor's exact
# depth stands in, saved as a depth directory (`--depth dir:PATH`).  The images are grey, so the
# photometric error has one distinct channel repeated three times.

# %%
depth_dir = work / "euroc_depth"
depth_dir.mkdir()
for j in range(len(euroc)):
    np.save(depth_dir / f"{j:06d}.npy", corridor.depth(j + 1))
init = NoisyGroundTruthPoses(euroc.poses, PoseNoise(0.05, 0.15, 0.02), seed=SEED)
for m in ("none", "doc"):
    r = run_sequence(euroc, m, DirectoryDepth(depth_dir), init, DOCConfig(), progress=False)
    result = evaluate(euroc.poses, r.poses, default_segment_lengths(euroc.poses))
    print(f"{m:4s}: RTE {result.rte_percent:.2f} %, ATE {result.ate.rmse:.3f} m")

# %% [markdown]
# **On a real download**: `docvo run rgbd_dataset_freiburg1_xyz --method none doc doc+ --depth gt
# --init gt-noisy --out out/fr1_xyz`, then `docvo eval rgbd_dataset_freiburg1_xyz/groundtruth.txt
# out/fr1_xyz/trajectory_doc.tum.txt`.

# %% [markdown]
# **Try it.** Write the TUM sequence with `without_depth=(3, 5, 9)` instead of `(5,)`.  Expected:
# the loader keeps three colour frames fewer (a colour frame without a depth image within 0.02 s
# is dropped, as TUM's `associate.py` drops it), and the kept frames' poses still match the
# corridor's exactly (the cell's assertion holds): the decoy poses 15 ms away are never taken.
