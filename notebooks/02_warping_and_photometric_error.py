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
# # 2. Warping and photometric error
#
# DOC refines a relative pose by making two images agree after an **inverse warp**: every pixel of
# one frame is back-projected with its depth, moved into the other camera, projected, and the other
# image is sampled there.  If depth and pose are right, the warped image equals the target image on
# every static, visible, Lambertian pixel; the remaining difference is the **photometric error** the
# correction minimises.
#
# This lesson builds the forward and backward warps of the paper (section III), shows the error maps
# before and after the correction (like the paper's Figure 3), and looks at what the truncation
# $M_{std}$ does to the error distribution.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (208, 64)          # (W, H)
FRAMES = 3                # frames rendered; the pair is (PAIR - 1, PAIR)
PAIR = 2
SEED = 0
N_MOVING_CARS = 2         # moving cars: pixels no rigid warp explains
TEXTURE_SIZE = 256
ROT_DEG = 0.7             # size of the pose error we start the correction from
TRANS_M = 0.06

# %%

import matplotlib.pyplot as plt
import numpy as np

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import prepare_frame, warp_term
from docvo.correction.photometric import l1_error, masked_mean_std
from docvo.correction.refine import refine_pair
from docvo.geometry.se3 import pose_exp, pose_inverse, relative_pose_error
from docvo.geometry.warp import inverse_warp
from docvo.study.cases import pair_from_sequence
from docvo.viz.figures import show_figure as show
from sim.sequence import generate_sequence



def rgb(x):
    """(1, 3, H, W) tensor -> (H, W, 3) array for imshow."""
    return x[0].permute(1, 2, 0).clamp(0, 1).numpy()


# %% [markdown]
# ## The two frames
#
# A street with moving cars, exact depth from the renderer, and the true relative pose
# $T = T_{i}^{i-1}$ (`T_prev_cur`: points of the current frame $i$ into the previous frame $i-1$).

# %%
seq = generate_sequence("street", FRAMES, SIZE, SEED, progress=False,
                        scene_params={"n_moving_cars": N_MOVING_CARS, "texture_size": TEXTURE_SIZE})
p = pair_from_sequence(seq, PAIR, explain="gt")
K = p.K
T_gt = p.T_gt[None]           # (1, 4, 4)
H, W = p.image_cur.shape[-2:]
fig, ax = plt.subplots(1, 2, figsize=(11, 1.8))
ax[0].imshow(rgb(p.image_prev)); ax[0].set_title(f"I_prev (frame {PAIR - 1})")
ax[1].imshow(rgb(p.image_cur)); ax[1].set_title(f"I_cur (frame {PAIR})")
for a in ax:
    a.set_axis_off()
show(fig)

# %% [markdown]
# ## Forward and backward inverse warps
#
# For a target pixel $p = (u, v)$ with depth $D_t(p)$, the inverse warp
# $$X_t = D_t(p)\, K^{-1} \begin{pmatrix} u \\ v \\ 1 \end{pmatrix},\qquad
# X_s = T_{s,t}\, X_t,\qquad p' = \pi(K X_s) = \left(\frac{(K X_s)_1}{(K X_s)_3}, \frac{(K X_s)_2}{(K X_s)_3}\right),
# \qquad I'_t(p) = I_s(p')$$
# samples the source image bilinearly where the target pixel lands: $\Pi(D_t, T_{s,t}, I_s, K)$.
# The back-projection $X_t$ does not depend on the pose, so the correction computes it once.
# A warped pixel is **valid** only if $D_t(p) > 0$, $(X_s)_z > 0$ and $p'$ falls inside the source.
#
# DOC uses both directions, linked by one pose:
# * **forward**: warp the previous image into the current frame,
#   $I'_{cur} = \Pi(D_{cur}, T, I_{prev}, K)$;
# * **backward**: warp the current image into the previous frame,
#   $I'_{prev} = \Pi(D_{prev}, T^{-1}, I_{cur}, K)$.

# %%
fwd, fwd_valid = inverse_warp(p.image_prev, p.depth_cur, T_gt, K)
bwd, bwd_valid = inverse_warp(p.image_cur, p.depth_prev, pose_inverse(T_gt), K)

fig, ax = plt.subplots(2, 3, figsize=(14, 2.9))
for row, (target, warped, valid, name) in enumerate(
    [(p.image_cur, fwd, fwd_valid, "forward: I_prev -> cur"), (p.image_prev, bwd, bwd_valid, "backward: I_cur -> prev")]
):
    err = l1_error(warped, target)[0, 0].numpy() * valid[0, 0].numpy()
    ax[row, 0].imshow(rgb(target)); ax[row, 0].set_title("target", fontsize=9)
    ax[row, 1].imshow(rgb(warped)); ax[row, 1].set_title(f"{name} (black: invalid)", fontsize=9)
    ax[row, 2].imshow(err, cmap="inferno", vmin=0, vmax=0.3); ax[row, 2].set_title("|I - I'| at the true pose", fontsize=9)
for a in ax.ravel():
    a.set_axis_off()
show(fig)
print(f"valid pixels: forward {fwd_valid.float().mean():.0%}, backward {bwd_valid.float().mean():.0%}")

# %% [markdown]
# At the true pose the error is small on smooth surfaces (the renderer's flat shading gives exact
# brightness constancy) but not zero: at this low resolution every texture and depth edge is a
# pixel wide, and bilinear resampling of an aliased image leaves thin error lines along them.  On
# top come the pixels no rigid warp can explain: the **moving cars** and **occlusions** (surfaces
# hidden in the source, so the sampled colour belongs to something else, e.g. beside the poles).
#
# Validity differs between the directions.  Under forward motion a pixel of the current frame lands
# nearer the image centre of the previous frame, so the forward warp is valid almost everywhere
# (except the sky, which has no depth); the backward warp moves the previous frame's pixels
# outwards and loses a border of pixels that left the current view.

# %% [markdown]
# ## The photometric error and its truncation $M_{std}$
#
# Per pixel, the error is the L1 distance over the colour channels (divided by the number of
# channels, so it stays in $[0, 1]$),
# $E(p) = \tfrac{1}{3}\lVert I_t(p) - I'_t(p) \rVert_1$.  DOC does not average it directly: the
# outlier rejecter
# $$M_{std}(E) = E \cdot \big[E < \mu(E) + \sigma(E)\big]$$
# drops every pixel whose error exceeds the mean plus one standard deviation of the valid errors
# (the threshold is computed per image and is a constant for the gradient).  The directional term
# is then
# $$E_s^t = \frac{1}{|\text{valid}|}\sum_{p\ \text{valid}} M(p)\, M_{std}(E)(p),\qquad M = M_o\, M_e ,$$
# with the occlusion and explainability masks of lesson 3, and the DOC energy is
# $E = E_{prev}^{cur}(T) + E_{cur}^{prev}(T^{-1})$.
#
# Why truncate?  The error distribution is a large peak of small errors (pixels the pose explains)
# with a long tail of large errors (pixels nothing can explain).  The tail would dominate a plain
# mean and pull the pose towards explaining a moving car.  Here is the distribution at a perturbed
# pose, the situation the correction starts from:

# %%
torch.manual_seed(SEED)
direction_r = torch.randn(3, dtype=torch.float64); direction_r /= direction_r.norm()
direction_t = torch.randn(3, dtype=torch.float64); direction_t /= direction_t.norm()
delta = torch.cat([direction_r * np.radians(ROT_DEG), direction_t * TRANS_M])
T_init = (T_gt.double() @ pose_exp(delta)).float()   # T_init = T_gt exp(delta)
r0, t0 = relative_pose_error(T_init.double(), T_gt.double())
print(f"initial pose error: {np.degrees(r0.item()):.2f} deg, {t0.item() * 100:.1f} cm")

prev = prepare_frame(p.image_prev, p.depth_prev, K[None], p.explain_prev)
cur = prepare_frame(p.image_cur, p.depth_cur, K[None], p.explain_cur)
plain = EnergyTerms(loss="l1", occlusion=False, explainability=False)
w0 = warp_term(prev, cur, T_init, K[None], plain)
valid = w0.valid[0, 0].numpy()
e = w0.error[0, 0].numpy()
mean, std = (x.item() for x in masked_mean_std(w0.error, w0.valid))
threshold = mean + std
kept = valid & (e < threshold)

fig, ax = plt.subplots(1, 2, figsize=(13, 2.6), gridspec_kw={"width_ratios": [1, 1.6]})
ax[0].hist(e[valid], bins=60, color="0.5")
ax[0].axvline(mean, color="C0", label=f"mean {mean:.3f}")
ax[0].axvline(threshold, color="C3", label=f"mean + std = {threshold:.3f}")
ax[0].set(yscale="log", xlabel="per-pixel L1 error", ylabel="pixels", title="forward error at the initial pose")
ax[0].legend(fontsize=8)
vis = np.zeros((H, W, 3))
vis[kept] = (0.2, 0.6, 0.2)
vis[valid & ~kept] = (0.9, 0.2, 0.2)
ax[1].imshow(vis)
ax[1].set_title(f"kept by M_std (green, {kept.sum() / valid.sum():.0%}) / truncated (red); black: invalid", fontsize=9)
ax[1].set_axis_off()
show(fig)
unexplainable = p.explain_cur[0, 0].numpy() == 0   # moving cars (the sky is invalid anyway)
print(f"truncated pixels: {(valid & ~kept).sum()} of {valid.sum()} valid; "
      f"of the valid pixels on moving cars {np.mean(~kept[valid & unexplainable]):.0%} are truncated")

# %% [markdown]
# The threshold cuts the tail, and the map shows where the tail lives: on strong image gradients,
# where a small pose error already gives a large error.  Only a small part of each moving car is
# truncated: the cars are nearly uniform in colour, so inside them a wrong warp still samples
# "car" and the error is small; only their outlines stand out.  $M_{std}$ removes large *errors*,
# not unexplainable *objects*; that is the job of the explainability mask (lesson 3).  Early in the
# optimisation it also discards some of the most pose-informative edge pixels; as the pose improves
# the error falls and the threshold falls with it.
#
# ## Before and after the correction (paper, Figure 3)
#
# `refine_pair` runs DOC: Adam on the 6-vector $(r, t)$ of $T$ for $N = 20$ iterations, keeping the
# best iterate by energy.

# %%
config = DOCConfig()
res = refine_pair(p.image_prev, p.image_cur, p.depth_prev, p.depth_cur, K, T_init, config, p.explain_prev, p.explain_cur)
r1, t1 = relative_pose_error(res.T.double(), T_gt.double())
print(f"energy {res.loss_initial.item():.4f} -> {res.loss.item():.4f} (best iterate {res.best_iteration.item()} of {config.iterations})")
print(f"pose error {np.degrees(r0.item()):.2f} deg, {t0.item() * 100:.1f} cm  ->  {np.degrees(r1.item()):.3f} deg, {t1.item() * 100:.2f} cm")
e_true = warp_term(prev, cur, T_gt, K[None], config.terms).loss + warp_term(cur, prev, pose_inverse(T_gt), K[None], config.terms).loss
print(f"for comparison, the energy at the true pose: {e_true.item():.4f}")

terms = config.terms
fig, ax = plt.subplots(3, 2, figsize=(11, 5.0))
for col, (T, name) in enumerate([(T_init, "before correction"), (res.T, "after DOC")]):
    wf = warp_term(prev, cur, T, K[None], terms)
    wb = warp_term(cur, prev, pose_inverse(T), K[None], terms)
    ax[0, col].imshow(rgb(wf.warped * wf.valid)); ax[0, col].set_title(f"warped I_prev, {name}", fontsize=9)
    ax[1, col].imshow((wf.error * wf.valid)[0, 0], cmap="inferno", vmin=0, vmax=0.3)
    ax[1, col].set_title(f"forward error, {name}: E = {wf.loss.item():.4f}", fontsize=9)
    ax[2, col].imshow((wb.error * wb.valid)[0, 0], cmap="inferno", vmin=0, vmax=0.3)
    ax[2, col].set_title(f"backward error, {name}: E = {wb.loss.item():.4f}", fontsize=9)
for a in ax.ravel():
    a.set_axis_off()
show(fig)

# %% [markdown]
# Before the correction every edge of the scene shows as a thick band (the warped image is
# displaced); after 20 Adam steps the bands have thinned to the one-pixel resampling lines seen at
# the true pose, plus the moving cars and the occlusion borders: the pixels that the masks of
# lesson 3 are meant to remove.

# %%
fig, ax = plt.subplots(figsize=(4.5, 2.6))
ax.plot(res.loss_history[:, 0].numpy(), "o-", ms=3)
ax.axvline(res.best_iteration.item(), color="k", ls=":", lw=0.8)
ax.set(xlabel="Adam iteration", ylabel="DOC energy E", title="energy per iteration (dotted: returned iterate)")
show(fig)

# %% [markdown]
# **Summary.** The inverse warp turns a pose hypothesis into a synthesised image; the masked,
# truncated L1 difference in both directions is the DOC energy.  $M_{std}$ keeps the pixels with
# errors below mean + std, so the unexplainable tail (moving objects, occlusions) does not steer
# the pose.

# %% [markdown]
# **Try it.** Set `ROT_DEG = 0` and `TRANS_M = 0`: the correction now starts at the true pose.
# Expected: the "before" error map already looks like the "after" one (what is left is what no
# rigid warp explains: the moving cars, the pixels that leave the image, disocclusions), and the
# correction stays at the truth (within 0.1 deg and 2 cm, the packaged property suite's
# fixed-point property).  Then try `ROT_DEG = 3`: outside DOC's 20-step basin, the "after" map
# keeps most of its structure.
