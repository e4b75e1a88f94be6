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
# # 6. Training the networks and correcting their poses
#
# DOC's first stage is a pair of networks trained self-supervised, Monodepth2-style: a **Depth-CNN**
# that maps one image to a depth map (and an explainability mask $M_e$), and a **Pose-CNN** that
# maps two images to their relative pose.  At inference both are frozen, and DOC corrects the
# Pose-CNN's pose using the Depth-CNN's depth.
#
# This lesson trains docvo's `tiny` networks for a few dozen steps on a few rendered frames, so you
# can watch the loss fall and follow the whole chain.  **Be warned: a short CPU run gives poor
# networks.**  The `tiny` preset trains for 2000 steps (`docvo train --config tiny`), the paper for
# 20 epochs of KITTI on a GPU; forty steps here only show that the machinery works.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (192, 64)      # (W, H): the tiny preset's training size, so nothing is resized
FRAMES = 8            # training frames (samples are the frames 1 .. FRAMES-2 with both neighbours)
SEED = 0
STEPS = 40            # optimiser steps (the tiny preset: 2000)
BATCH = 2
TEXTURE_SIZE = 256
KEEP_OUTPUTS = False  # True keeps the checkpoint directory (printed below) after the last cell

# %%
import shutil
import tempfile
import time
import warnings
from dataclasses import replace
from pathlib import Path

warnings.filterwarnings("ignore", message="IProgress not found")  # tqdm.auto without ipywidgets
import matplotlib.pyplot as plt
import numpy as np

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair
from docvo.geometry.se3 import relative_pose_error
from docvo.networks.checkpoint import load_networks
from docvo.training.config import preset
from docvo.training.trainer import train
from docvo.viz.figures import show_figure as show
from sim.sequence import generate_sequence



# %% [markdown]
# ## Training data: a rendered stereo drive
#
# Self-supervision needs no labels, only images: the loss asks that the target frame be
# re-synthesised from its temporal neighbours (with the predicted depth and pose) and from the
# stereo partner (with the predicted depth and the known baseline $b$, which gives the depth its
# **metric** scale, as in the paper).  The renderer supplies the right camera of a stereo rig.
# A second, held-out sequence (another seed: another street) is used for testing.

# %%
train_seq = generate_sequence("street", FRAMES, SIZE, SEED, progress=False, scene_params={"texture_size": TEXTURE_SIZE})
test_seq = generate_sequence("street", 3, SIZE, SEED + 1, progress=False, scene_params={"texture_size": TEXTURE_SIZE})
print(f"training: {len(train_seq)} frames {train_seq.size}, stereo baseline {train_seq.baseline} m; test: {len(test_seq)} frames")
fig, ax = plt.subplots(1, 2, figsize=(10, 1.7))
ax[0].imshow(train_seq.image(1)); ax[0].set_title("left")
ax[1].imshow(train_seq.image_right(1)); ax[1].set_title("right (stereo partner)")
for a in ax:
    a.set_axis_off()
show(fig)

# %% [markdown]
# ## The loss
#
# For the target frame $I_t$ and each source $s \in \{t-1, t+1, \text{right}\}$, with the Depth-CNN's
# depth $D_t$ and the pose $T_{s,t}$ (Pose-CNN for the temporal neighbours, the known rig for the
# stereo partner), the synthesised image is $I_{s \to t} = \Pi(D_t, T_{s,t}, I_s, K)$ and the
# photometric error is Monodepth2's
# $$pe(I_t, I_{s\to t}) = w\, \frac{1 - \mathrm{SSIM}(I_t, I_{s\to t})}{2} + (1 - w)\, \lVert I_t - I_{s\to t} \rVert_1,
# \qquad w = 0.85 .$$
# Per pixel the minimum over the sources is taken (a pixel occluded in one source is usually visible
# in another), plus an edge-aware smoothness term on the disparity and SfM-Learner's
# regulariser on the explainability mask, at several scales.  Adam, lr 5e-4 for the tiny preset,
# dropped 10x for the last quarter of the steps.
#
# The run below is the Python form of `docvo train --data DIR --config tiny --steps 40 --out DIR`
# (`docvo.cli.train` opens the sequence directories, then calls `train`); here the sequences are in
# memory and the outputs go to a temporary directory.

# %%
config = replace(preset("tiny"), steps=STEPS, batch_size=BATCH, seed=SEED, log_every=2,
                 checkpoint_every=0, val_every=0)
out_dir = tempfile.mkdtemp(prefix="docvo_nb06_")
t0 = time.perf_counter()
result = train(config, [train_seq], out_dir, progress=False)
hist = result.history
print(f"{result.step} steps of batch {BATCH} in {time.perf_counter() - t0:.0f} s; checkpoint and networks.pt in {out_dir}")
fig, ax = plt.subplots(figsize=(5, 2.6))
ax.plot([h["step"] for h in hist], [h["total"] for h in hist], "o-", ms=3)
ax.axvline(config.lr_drop_step, color="k", ls=":", lw=0.8)
ax.set(xlabel="step", ylabel="training loss", title="the loss falls (dotted: lr drop)")
show(fig)
print(f"loss {hist[0]['total']:.4f} -> {hist[-1]['total']:.4f}; loss terms logged: {sorted(k for k in hist[-1] if k not in ('step', 'lr', 'images_per_s'))}")

# %% [markdown]
# ## Depth and explainability from the Depth-CNN
#
# `load_networks` rebuilds both networks from the checkpoint file alone (configuration and weights)
# in eval mode.  `depth_net.predict(image)` returns metric planar depth and $M_e \in (0, 1)$.

# %%
depth_net, pose_net = load_networks(os.path.join(out_dir, "networks.pt"))


def tensor(img):
    return torch.from_numpy(np.ascontiguousarray(img, dtype=np.float32)).permute(2, 0, 1)[None]


images = [tensor(test_seq.image(i)) for i in range(len(test_seq))]
with torch.no_grad():
    preds = [depth_net.predict(im) for im in images]
d_pred = preds[1][0][0, 0].numpy()
e_pred = preds[1][1][0, 0].numpy()
d_true = test_seq.depth(1)
valid = d_true > 0
abs_rel = np.mean(np.abs(d_pred[valid] - d_true[valid]) / d_true[valid])
fig, ax = plt.subplots(2, 2, figsize=(11, 3.3))
vmax = np.percentile(d_true[valid], 95)
ax[0, 0].imshow(test_seq.image(1)); ax[0, 0].set_title("test image (a street not seen in training)", fontsize=9)
ax[0, 1].imshow(np.ma.masked_equal(d_true, 0), cmap="magma_r", vmin=0, vmax=vmax); ax[0, 1].set_title("true depth", fontsize=9)
ax[1, 0].imshow(d_pred, cmap="magma_r", vmin=0, vmax=vmax); ax[1, 0].set_title(f"Depth-CNN depth (abs. rel. error {abs_rel:.2f})", fontsize=9)
ax[1, 1].imshow(e_pred, cmap="gray", vmin=0, vmax=1); ax[1, 1].set_title("Depth-CNN explainability M_e", fontsize=9)
for a in ax.ravel():
    a.set_axis_off()
show(fig)
print(f"median depth: predicted {np.median(d_pred[valid]):.1f} m, true {np.median(d_true[valid]):.1f} m")

# %% [markdown]
# After so few steps the depth is a blur, typically with the wrong overall range as well (compare
# the medians printed above): honest numbers for a forty-step CPU run.  The loss has only begun
# to fall.  A trained Depth-CNN has an absolute relative error around 0.1 on KITTI.
#
# ## The Pose-CNN's pose, corrected by DOC
#
# `pose_net.predict(I_prev, I_cur)` gives $T_{prev,cur}$ directly.  DOC then refines it with the
# Depth-CNN's depth and $M_e$, exactly as in the pipeline (`docvo run --init network --depth
# network --checkpoint networks.pt`).  For comparison, the same correction with the renderer's exact
# depth shows what the correction could do with a good Depth-CNN.

# %%
p_img, c_img = images[1], images[2]
T_gt = torch.from_numpy(np.linalg.inv(test_seq.poses[1]) @ test_seq.poses[2]).float()[None]
with torch.no_grad():
    T_cnn = pose_net.predict(p_img, c_img).float()
K = torch.from_numpy(test_seq.K).float()
(dp, ep), (dc, ec) = preds[1], preds[2]
exact_prev = torch.from_numpy(test_seq.depth(1))[None, None]
exact_cur = torch.from_numpy(test_seq.depth(2))[None, None]
cases = {
    "Pose-CNN": T_cnn,
    "DOC, Depth-CNN depth and M_e": refine_pair(p_img, c_img, dp, dc, K, T_cnn, DOCConfig(), ep, ec).T,
    "DOC, exact depth": refine_pair(p_img, c_img, exact_prev, exact_cur, K, T_cnn, DOCConfig()).T,
    "DOC, exact depth, 100 it, lr_t 2e-2": refine_pair(
        p_img, c_img, exact_prev, exact_cur, K, T_cnn, DOCConfig(iterations=100, lr_translation=2e-2)).T,
}
print(f"true motion: {T_gt[0, :3, 3].norm():.2f} m; Pose-CNN says {T_cnn[0, :3, 3].norm():.2f} m\n")
print(f"{'estimate':40s} {'rotation error (deg)':>21s} {'translation error (m)':>22s}")
for name, T in cases.items():
    r, t = relative_pose_error(T.double(), T_gt.double())
    print(f"{name:40s} {np.degrees(r.item()):21.3f} {t.item():22.3f}")

# %% [markdown]
# Read the rows with lesson 4 in mind.  The undertrained Pose-CNN is off by a large fraction of
# the true 1 m step, far outside DOC's basin: 20 Adam iterations at lr 5e-3 move the translation by
# at most about $20 \times 0.005 = 0.1$ m, so the default correction can only remove part of the
# error even with exact depth, and with the blurred Depth-CNN depth the energy's minimum itself is
# in the wrong place: the correction lowers the *energy* (it never returns an iterate with a higher
# energy than its start) and may still make the *pose* worse.  A bigger iteration budget with exact depth shows that the energy does point
# the right way.  With properly trained networks (thousands of steps, the paper's 20 epochs) the
# Pose-CNN lands within a few centimetres and the Depth-CNN's depth is good enough, which is the
# regime where DOC's 20 iterations pay off (lesson 5).
#
# ## The shipped networks: 1000 steps instead of 40
#
# The repository carries the `tiny` networks trained for 1000 steps on three other rendered streets
# (`checkpoints/tiny_street/`, reproduced by `make checkpoint`; about 15 CPU minutes).  Here they
# meet a street they have never seen (seed 0, at the 416x128 of their training renders) and the same
# estimates are compared.  Now the Pose-CNN lands within a few centimetres and the Depth-CNN's
# abs. rel. error is under 0.1: DOC's 20 default iterations shrink the translation error (by about
# half with network depth, more with exact depth).  On one frame the rotation, already within
# about 0.05 deg, may move either way: a fraction of a tenth of a degree is the size of the
# energy's own offset from the truth (lesson 4).  Over a whole drive the gain shows in both (the
# README's network table, which `make demo` computes over 150 frames: RTE 7.4 % -> 1.6 %).

# %%
from docvo.networks.config import SHIPPED_CHECKPOINT

shipped = Path(SHIPPED_CHECKPOINT)  # package data: there in the checkout and in an installed wheel
if not shipped.is_file():
    print(f"no shipped checkpoint at {shipped}: skipping")
else:
    depth_net, pose_net = load_networks(shipped)
    held_out = generate_sequence("street", 3, (416, 128), 0, progress=False)
    imgs = [tensor(held_out.image(i)) for i in range(3)]
    with torch.no_grad():
        (dp, ep), (dc, ec) = depth_net.predict(imgs[1]), depth_net.predict(imgs[2])
        T_cnn = pose_net.predict(imgs[1], imgs[2]).float()
    T_gt = torch.from_numpy(np.linalg.inv(held_out.poses[1]) @ held_out.poses[2]).float()[None]
    K = torch.from_numpy(held_out.K).float()
    exact = [torch.from_numpy(held_out.depth(i))[None, None] for i in (1, 2)]
    d_true = held_out.depth(2)
    valid = d_true > 0
    d_pred = dc[0, 0].numpy()
    print(f"Depth-CNN abs. rel. error on this frame: {np.mean(np.abs(d_pred[valid] - d_true[valid]) / d_true[valid]):.3f}")
    cases = {
        "Pose-CNN (shipped)": T_cnn,
        "DOC, Depth-CNN depth and M_e": refine_pair(imgs[1], imgs[2], dp, dc, K, T_cnn, DOCConfig(), ep, ec).T,
        "DOC, exact depth": refine_pair(imgs[1], imgs[2], *exact, K, T_cnn, DOCConfig()).T,
    }
    print(f"true motion: {T_gt[0, :3, 3].norm():.2f} m; Pose-CNN says {T_cnn[0, :3, 3].norm():.2f} m\n")
    print(f"{'estimate':40s} {'rotation error (deg)':>21s} {'translation error (m)':>22s}")
    for name, T in cases.items():
        r, t = relative_pose_error(T.double(), T_gt.double())
        print(f"{name:40s} {np.degrees(r.item()):21.3f} {t.item():22.3f}")

# %% [markdown]
# **Summary.** `docvo.training.trainer.train` (or `docvo train`) trains the Depth-CNN and Pose-CNN
# self-supervised from rendered stereo sequences; `load_networks` gives frozen networks with
# `predict` hooks for depth, explainability and pose; DOC refines the Pose-CNN's pose with the
# Depth-CNN's depth.  Train for much longer than forty steps before believing any number: the shipped 1000-step networks
# are the smallest run here that DOC can improve on.

# %%
if not KEEP_OUTPUTS:
    shutil.rmtree(out_dir, ignore_errors=True)

# %% [markdown]
# **Try it.** Set `STEPS = 120` (three times as many).  Expected: the training loss in the
# history ends lower than after 40 steps, and the Depth-CNN's maps show more structure, but they
# stay far from the shipped networks' (1000 steps on 600 frames): a few minutes of CPU training
# teaches the method, not a usable network.
