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
# # 5. The full pipeline: none, DOC and DOC+ on a rendered sequence
#
# Visual odometry chains relative poses into a trajectory,
# $$T_{w,0} = I,\qquad T_{w,i} = T_{w,i-1}\, T_{i-1,i},$$
# so every error in a relative pose stays in the trajectory forever.  DOC corrects each
# $T_{i-1,i}$ as it arrives, from the two frames; DOC+ uses three frames and also re-refines the
# previous relative pose.  This lesson runs the whole pipeline on a rendered street with noisy
# initial poses standing in for a Pose-CNN, and compares the trajectories as the paper's Table II
# does.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (208, 64)          # (W, H)
FRAMES = 30               # 1 m per frame: a 29 m drive
SEED = 0
N_MOVING_CARS = 2
TEXTURE_SIZE = 256
SCALE_BIAS = 0.05         # initial poses: every translation 5 % too long (monocular scale drift)
ROT_NOISE_DEG = 0.15      # per-axis rotation noise per frame
TRANS_NOISE_M = 0.02      # per-axis translation noise per frame

# %%
import warnings

warnings.filterwarnings("ignore", message="IProgress not found")  # tqdm.auto without ipywidgets
import matplotlib.pyplot as plt
import numpy as np

from docvo.correction.config import DOCConfig
from docvo.metrics.trajectory import default_segment_lengths, evaluate, frame_to_frame_errors
from docvo.viz.figures import show_figure as show
from docvo.vo.depth_sources import GroundTruthDepth
from docvo.vo.experiment_result import format_table
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses
from docvo.vo.settings import PoseNoise
from sim.sequence import generate_sequence



# %% [markdown]
# ## The sequence and the initial poses
#
# The initial relative poses are the true ones with a seeded "drifting network" noise:
# $$\tilde T_{i-1,i} = \begin{pmatrix} R\, \exp([\omega]_\times) & (1 + b)\, t + e \\ 0 & 1 \end{pmatrix},
# \qquad \omega \sim \mathcal N(0, \sigma_r^2 I),\ e \sim \mathcal N(0, \sigma_t^2 I),$$
# with a scale bias $b$: a monocular network's usual failure is a wrong scale, which chaining turns
# into a steadily growing error.  Depth is the renderer's exact depth, and $M_e$ its exact
# explainable mask (lesson 6 replaces both with networks).

# %%
seq = generate_sequence("street", FRAMES, SIZE, SEED, progress=False,
                        scene_params={"n_moving_cars": N_MOVING_CARS, "texture_size": TEXTURE_SIZE})
gt = np.asarray(seq.poses)
init = NoisyGroundTruthPoses(gt, PoseNoise(SCALE_BIAS, ROT_NOISE_DEG, TRANS_NOISE_M), seed=SEED)
depth = GroundTruthDepth(seq)
print(f"{len(seq)} frames of {seq.size[0]}x{seq.size[1]}; path length {np.linalg.norm(np.diff(gt[:, :3, 3], axis=0), axis=1).sum():.1f} m")

# %% [markdown]
# ## Running the methods
#
# * **none**: chain the initial poses as they are.
# * **DOC**: for each new frame, refine $T_{i-1,i}$ by minimising
#   $E = E_{i-1}^{i}(T) + E_{i}^{i-1}(T^{-1})$ with Adam, 20 iterations (lessons 2-4).
# * **DOC+**: three frames $i-2, i-1, i$ and both relative poses,
#   $$E = \alpha\,\big(E_{i-1}^{i} + E_{i}^{i-1}\big) + (1-\alpha)\,\big(E_{i-2}^{i} + E_{i}^{i-2}\big),
#   \qquad T_{i-2,i} = T_{i-2,i-1}\, T_{i-1,i},\quad \alpha = 0.8,$$
#   where $T_{i-2,i-1}$ (already refined at the previous frame) moves with a 10x smaller rate and
#   the trajectory keeps its re-refined value.  The wider baseline of the pair $(i-2, i)$ makes
#   forward translation, the weak direction, better observable.

# %%
config = DOCConfig()
runs = {m: run_sequence(seq, m, depth, init, config, progress=False) for m in ("none", "doc", "doc+")}
for m, r in runs.items():
    extra = "" if m == "none" else f", energy lowered on {np.mean(r.loss_final < r.loss_initial):.0%} of the frames, fell back on {r.fell_back.sum()}"
    print(f"{m:5s}: {r.seconds:5.1f} s ({r.fps:.1f} frames/s on this CPU){extra}")

# %% [markdown]
# ## Trajectories
#
# Drawn in the first camera's frame (OpenCV: $x$ right, $z$ forward), seen from above, without any
# alignment: what the chained estimate really does.

# %%
labels = {"none": "initial poses (none)", "doc": "DOC", "doc+": "DOC+"}
fig, ax = plt.subplots(1, 3, figsize=(13, 3.2), gridspec_kw={"width_ratios": [1, 1.3, 1.3]})
ax[0].plot(gt[:, 0, 3], gt[:, 2, 3], "k-", lw=2, label="ground truth")
for m, r in runs.items():
    ax[0].plot(r.poses[:, 0, 3], r.poses[:, 2, 3], ".-", ms=3, label=labels[m])
ax[0].set(xlabel="x (m)", ylabel="z (m)", title="top view (x axis stretched)")
ax[0].legend(fontsize=7)
for m, r in runs.items():
    et, er = frame_to_frame_errors(gt, r.poses)
    ax[1].plot(np.arange(1, FRAMES), 100 * et, ".-", label=labels[m])
    ax[2].plot(np.arange(1, FRAMES), er, ".-", label=labels[m])
    ax[1].set(xlabel="frame", ylabel="cm", title="relative translation error per frame")
    ax[2].set(xlabel="frame", ylabel="deg", title="relative rotation error per frame")
ax[2].legend(fontsize=7)
show(fig)

pos_err = {m: np.linalg.norm(r.poses[:, :3, 3] - gt[:, :3, 3], axis=1) for m, r in runs.items()}
print("end-point error (no alignment): " + ", ".join(f"{labels[m]} {pos_err[m][-1]:.2f} m" for m in runs))

# %% [markdown]
# ## Table II style comparison
#
# The paper reports KITTI's metrics:
# * **RTE** (%) and **RRE** (deg/100 m): for every start frame (every 10 frames) and segment
#   length $L$, the end frame is the first whose distance along the ground-truth path exceeds $L$;
#   $E = (T_{e,f}^{-1} T_{e,l})^{-1} (T_{w,f}^{-1} T_{w,l})$, $t_{err} = \lVert E_t \rVert / L$,
#   $r_{err} = \angle(E_R) / L$, averaged over all pooled segments.  KITTI uses 100, ..., 800 m; a
#   short rendered drive needs shorter segments, so the lengths are scaled to the path and
#   **printed with every result**;
# * **ATE** (m): RMSE of the positions after an SE(3) (Umeyama) alignment.

# %%
lengths = default_segment_lengths(gt)
evaluations = {m: evaluate(gt, r.poses, lengths, "se3") for m, r in runs.items()}
print(f"segment lengths: {', '.join(f'{x:g}' for x in lengths)} m "
      f"(segments per length: {evaluations['none'].segments_per_length})\n")
print(format_table(evaluations, runs, lengths, "ground truth + noise (scale bias "
                   f"{SCALE_BIAS:g}, {ROT_NOISE_DEG:g} deg, {TRANS_NOISE_M:g} m per frame)"))
print()
for m, e in evaluations.items():
    print(f"{labels[m]:22s} {e}")

# %% [markdown]
# Both corrections remove most of the error of the noisy initial poses, in rotation and in
# translation; the scale bias, which no single frame pair can reveal without depth, is corrected
# because the depth is metric.  On this tiny, short sequence the difference between DOC and DOC+
# is small and can go either way; the paper's gains of DOC+ come from long KITTI drives.  The
# frames-per-second column is this shared 2-core CPU at 208x64, not the paper's GPU.
#
# **Summary.** `run_sequence(seq, method, depth_source, pose_source, config)` chains corrected
# relative poses into a trajectory; `evaluate` computes RTE/RRE on segment lengths it reports, ATE
# and RPE.  `docvo run` / `docvo.vo.experiment.run_experiment` do the same and also write
# trajectories, metrics and figures to a directory.

# %% [markdown]
# **Try it.** Set `SCALE_BIAS = 0`, `ROT_NOISE_DEG = 0` and `TRANS_NOISE_M = 0`: the initial poses
# are now the true relative poses.  Expected: `none` scores RTE 0 and ATE 0 (it chains exact
# poses), and DOC and DOC+ stay close to that but not at 0: they stop at the energy's own minimum,
# which lies a few hundredths of a degree and a few millimetres from the truth on the street.
