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
# # 3. Masks: occlusion and explainability
#
# The DOC energy weights every pixel with $M = M_o\, M_e$ before averaging (paper, eq. 4-6):
# * $M_o$, the **occlusion mask**, drops target pixels whose surface is hidden in the source image
#   (the sampled colour belongs to the occluder);
# * $M_e$, the **explainability mask**, predicted by the Depth-CNN, drops pixels a rigid warp cannot
#   explain: moving objects, specular surfaces.
#
# Because the renderer knows the exact occlusion and the exact set of static Lambertian pixels, we
# can measure both masks against ground truth.  The scene is a street with thin poles (occluders)
# and moving cars.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (208, 64)      # (W, H)
FRAMES = 6
PAIR = 5              # the pair (PAIR - 1, PAIR)
SEED = 0
N_MOVING_CARS = 4
TEXTURE_SIZE = 256
TRIALS = 4            # perturbations per magnitude in the small mask study at the end
VARIANT = "street-busy"   # near occluders and traffic (sim.variants)
VARIANT_SEED = 5          # not a seed the shipped networks were trained on (1-4)
VARIANT_SIZE = (416, 128)  # the shipped Depth-CNN's training size

# %%
import warnings

warnings.filterwarnings("ignore", message="IProgress not found")  # tqdm.auto without ipywidgets
import matplotlib.pyplot as plt
import numpy as np
from dataclasses import replace

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import prepare_frame, warp_term
from docvo.geometry.se3 import pose_inverse
from docvo.study.perturbations import make_table
from docvo.study.mask_scoring import D_MAX_M, network_explainer, pair_mask_counts, phenomenon_shares, pool, rates
from docvo.study.cases import pair_from_sequence
from docvo.study.report import summarise
from docvo.study.success import SuccessCriterion
from docvo.study.trials import run_trials
from docvo.viz.figures import show_figure as show
from sim.groundtruth import depth_edges, pair_ground_truth
from sim.sequence import generate_sequence



def rgb(x):
    return x[0].permute(1, 2, 0).clamp(0, 1).numpy()


# %%
seq = generate_sequence("street", FRAMES, SIZE, SEED, progress=False,
                        scene_params={"n_moving_cars": N_MOVING_CARS, "texture_size": TEXTURE_SIZE})
p = pair_from_sequence(seq, PAIR, explain="gt")
K = p.K[None]
T = p.T_gt[None]
prev = prepare_frame(p.image_prev, p.depth_prev, K)
cur = prepare_frame(p.image_cur, p.depth_cur, K)
H, W = p.image_cur.shape[-2:]
print(f"pair ({PAIR - 1}, {PAIR}): the camera moved {T[0, 2, 3]:.2f} m forward; "
      f"{seq.dynamic_mask(PAIR).sum()} pixels on moving cars, {seq.occlusion(PAIR).sum()} occluded pixels")
fig, ax = plt.subplots(1, 2, figsize=(11, 1.8))
ax[0].imshow(rgb(p.image_prev)); ax[0].set_title(f"frame {PAIR - 1}")
ax[1].imshow(rgb(p.image_cur)); ax[1].set_title(f"frame {PAIR}")
for a in ax:
    a.set_axis_off()
show(fig)

# %% [markdown]
# ## Occlusion: the printed form and the motion-compensated form
#
# Warp a source frame $s$ into a target frame $t$ with $T_{s,t}$.  Target pixel $p$ back-projects to
# $X_t$; in the source camera the point is $X_s = T_{s,t} X_t$ with depth $z_s(p) = (X_s)_z$, and it
# lands at $p'$.  The source depth map sampled there, $D_s(p')$, is the depth of whatever the source
# camera sees at $p'$.  If that is *nearer* than the point itself, something hides the point:
#
# $$\textbf{compensated:}\quad M_o(p) = \big[\, D_s(p') > z_s(p)\,(1 - \tau) \;\lor\; D_t(p) > d_m \,\big].$$
#
# The paper (after Gordon et al.) prints the test against the **target** depth instead:
#
# $$\textbf{printed:}\quad M_o(p) = \big[\, \Pi(D_t, T, D_s, K)(p) > D_t(p) \;\lor\; D_t(p) > d_m \,\big],$$
#
# where $\Pi(D_t, T, D_s, K)(p) = D_s(p')$.  (docvo gives both forms the same relative tolerance
# $\tau = 2\%$ for bilinear blending.)  The two forms differ by the change of $z$ between the
# frames.  Under forward motion by $t_z$, a static point has $z_s \approx D_t + t_z$ in the forward
# warp (the previous camera was farther away) and $z_s \approx D_t - t_z$ in the **backward** warp
# (the current camera is nearer).  So in the backward warp a visible point has
# $D_s(p') = z_s \approx D_t - t_z < D_t$, and the printed test flags it as occluded: it
# **misfires on every visible pixel** whose depth change $t_z$ exceeds the tolerance, i.e. closer
# than $t_z / \tau$.  In the forward warp it errs the other way (an occluder up to $t_z$ in front of
# the point passes), so it misses occlusions.
#
# Ground truth for the forward warp is the renderer's occlusion of frame $i$ in frame $i-1$; for the
# backward warp we compute it the same way with the frames swapped (`sim.groundtruth`, static
# geometry; the moving cars are left out of that comparison).

# %%
gt_fwd = np.asarray(seq.occlusion(PAIR), bool)
back = pair_ground_truth(seq.depth(PAIR - 1), seq.depth(PAIR), seq.K, seq.poses[PAIR - 1], seq.poses[PAIR])
static_prev = ~np.asarray(seq.dynamic_mask(PAIR - 1), bool)
gt_bwd = back.occlusion & static_prev


def flagged(src, tgt, T_src_tgt, form, d_max):
    """(occluded-by-the-mask, valid) of the warp src -> tgt at the true pose."""
    w = warp_term(src, tgt, T_src_tgt, K, EnergyTerms(loss="l1", occlusion=True, occlusion_form=form, d_max=d_max))
    valid = w.valid[0, 0].numpy()
    return ~w.occlusion[0, 0].numpy() & valid, valid


def pr(flag, truth, valid):
    f, t = flag & valid, truth & valid
    tp = (f & t).sum()
    return f.sum(), tp / max(f.sum(), 1), tp / max(t.sum(), 1)


directions = {"forward (prev -> cur)": (prev, cur, T, gt_fwd), "backward (cur -> prev)": (cur, prev, pose_inverse(T), gt_bwd)}
fig, ax = plt.subplots(2, 3, figsize=(14, 2.9))
print(f"{'warp':24s} {'form':12s} {'d_m':>5s} {'flagged':>8s} {'precision':>9s} {'recall':>7s}")
for row, (name, (src, tgt, Tst, truth)) in enumerate(directions.items()):
    ax[row, 0].imshow(truth, cmap="gray"); ax[row, 0].set_title(f"{name}: true occlusion ({truth.sum()} px)", fontsize=9)
    for col, form in enumerate(("printed", "compensated"), start=1):
        for d_max in (float("inf"), 5.0):
            f, valid = flagged(src, tgt, Tst, form, d_max)
            n, prec, rec = pr(f, truth, valid)
            print(f"{name:24s} {form:12s} {d_max:5.0f} {n:8d} {prec:9.2f} {rec:7.2f}")
            if d_max == float("inf"):
                ax[row, col].imshow(f, cmap="gray")
                ax[row, col].set_title(f"{form}, no d_m: {n} px flagged", fontsize=9)
for a in ax.ravel():
    a.set_axis_off()
show(fig)

# %% [markdown]
# Read the table (precision: fraction of flagged pixels that really are occluded; recall: fraction
# of occluded pixels flagged).  Without $d_m$:
# * **backward warp**: the printed form flags thousands of visible pixels (the road, the facades),
#   precision near 0: exactly the misfire derived above.  The compensated form flags a few hundred
#   and finds every true occlusion.
# * **forward warp**: both forms find most occlusions.  The printed test is lenient by $t_z$ there,
#   so it flags less; the compensated form's extra "false alarms" are explained below.
#
# Where do the compensated form's false alarms in the forward warp come from?

# %%
f_comp, valid_fwd = flagged(prev, cur, T, "compensated", float("inf"))
dyn_cur = np.asarray(seq.dynamic_mask(PAIR), bool)
edges = depth_edges(seq.depth(PAIR)) & ~gt_fwd & ~dyn_cur
print(f"flagged {f_comp.sum()}: truly occluded {(f_comp & gt_fwd).sum()}, "
      f"on moving cars {(f_comp & dyn_cur & ~gt_fwd).sum()}, at depth edges {(f_comp & edges).sum()}, "
      f"elsewhere {(f_comp & ~gt_fwd & ~dyn_cur & ~edges).sum()}")

# %% [markdown]
# Two kinds, both harmless: pixels at **depth edges**, where the bilinear sample of the source
# depth blends the foreground and the background and so reads nearer than the point, and pixels
# on **moving cars**: the warp at the camera's pose treats them as static, so they land on the
# wrong spot, which is usually nearer or farther; the renderer's ground truth moves the car with
# its own motion and does not count them.  Masking either kind only removes pixels whose error is
# unreliable anyway.
#
# ## What $d_m = 5$ m does on a street
#
# Both forms keep every pixel with $D_t > d_m$ unconditionally.  The paper's $d_m = 5$ m was meant
# to ignore far pixels, whose estimated depth is unreliable.  On a street, though, almost every
# pixel is farther than 5 m:

# %%
d = seq.depth(PAIR)
far = (d > 5.0).sum() / max((d > 0).sum(), 1)
fig, ax = plt.subplots(1, 2, figsize=(12, 2.2), gridspec_kw={"width_ratios": [1, 1.5]})
ax[0].hist(d[d > 0], bins=np.geomspace(1, d.max() + 1, 50), color="0.5")
ax[0].axvline(5.0, color="C3", label="d_m = 5 m")
ax[0].set(xscale="log", xlabel="depth (m)", ylabel="pixels", title=f"{far:.0%} of the pixels are farther than d_m")
print(f"nearest geometry in frame {PAIR}: {d[d > 0].min():.2f} m; pixels farther than 5 m: {far:.1%}")
ax[0].legend(fontsize=8)
ax[1].imshow(d > 5.0, cmap="gray")
ax[1].set_title("white: D > d_m, never masked (occlusion test disabled)", fontsize=9)
ax[1].set_axis_off()
show(fig)

# %% [markdown]
# With $d_m = 5$ m the occlusion mask is **disabled for every pixel farther than 5 m**: on this
# street the rows with `d_m = 5` in the table above flag (almost) nothing, whichever form, and the
# occlusions behind the poles (which stand 5 to 30 m away) are never removed.  `DOCConfig` keeps
# the paper's $d_m = 5$ as its default; `d_max=float("inf")` disables $d_m$ and lets the depth test
# decide everywhere.  With exact depth that is clearly better; with a network's depth the far
# pixels' errors are what $d_m$ protects against.
#
# The study module `docvo.study.mask_scoring` computes the same precision/recall for the forward
# warp, together with how well the truncation $M_{std}$ alone catches unexplainable pixels:

# %%
q = pair_mask_counts(seq, PAIR)
for key, c in q.items():
    r = rates(c)
    print(f"{key:42s} flagged {c['flagged']:5d}  precision {r['precision']:.2f}  recall {r['recall']:.2f}")

# %% [markdown]
# ## A street where the masks have work: near occluders and traffic
#
# On KITTI the occluders that matter (parked cars, poles, pedestrians) are a few metres from the
# camera, and moving objects cover a real share of the image.  The scene variants of `sim.variants`
# put them back: `street-occluders` has posts 1.5-1.8 m from the camera's path in front of parked
# cars and vans (2.2-4 m), `street-traffic` has cars overtaking 3.5 m to the left and pedestrians
# and cyclists crossing ahead, and `street-busy` has both.  Objects this near must be tall to be
# seen at all: the KITTI-like image spans only $\pm 15^\circ$ vertically.
#
# Below, one pair of `street-busy` at the shipped networks' size, with the exact masks (left)
# beside each estimated mask.

# %%
from docvo.networks.config import SHIPPED_CHECKPOINT

CHECKPOINT = SHIPPED_CHECKPOINT  # the shipped networks, package data of docvo.networks
vseq = generate_sequence(VARIANT, FRAMES, VARIANT_SIZE, VARIANT_SEED, progress=False)
i = PAIR
vp = pair_from_sequence(vseq, i, explain="gt")
vK, vT = vp.K[None], vp.T_gt[None]
vprev, vcur = prepare_frame(vp.image_prev, vp.depth_prev, vK), prepare_frame(vp.image_cur, vp.depth_cur, vK)
shares = phenomenon_shares(vseq, i)
print(", ".join(f"{k.replace('_', ' ')} {100 * v:.2f} %" for k, v in shares.items()))


def removed(terms):
    """(pixels the mask removes, valid) of the forward warp at the true pose."""
    w = warp_term(vprev, vcur, vT, vK, terms)
    valid = w.valid[0, 0].numpy()
    kept = w.occlusion[0, 0].numpy() if terms.occlusion else (w.weight[0, 0].numpy() > 0)
    return ~kept & valid, valid


v_occ = np.asarray(vseq.occlusion(i), bool)
v_depth = np.asarray(vseq.depth(i))
v_unexpl = ~np.asarray(vseq.explainable_mask(i), bool) & (v_depth > 0)
occ5, valid_v = removed(EnergyTerms(loss="l1", occlusion=True, d_max=5.0))
occ_inf, _ = removed(EnergyTerms(loss="l1", occlusion=True, d_max=float("inf")))
mstd, _ = removed(EnergyTerms(loss="l1_truncated", occlusion=False))
explainers = {}
if os.path.isfile(CHECKPOINT):
    explainers["shipped"] = network_explainer(CHECKPOINT)
    with torch.no_grad():
        net_flag = (explainers["shipped"](vp.image_cur.float())[0, 0].numpy() < 0.5) & valid_v
else:
    print(f"{CHECKPOINT} is missing: no network panel (make checkpoint trains it)")
    net_flag = np.zeros_like(valid_v)
panels = [
    (rgb(vp.image_cur), f"{VARIANT}, frame {i}"), (v_occ & valid_v, "exact occlusion"),
    (v_occ & valid_v & (v_depth <= 5.0), "exact occlusion within 5 m"), (occ5, "M_o compensated, d_m = 5 m: removed"),
    (occ_inf, "M_o compensated, no d_m: removed"), (v_unexpl & valid_v, "exact unexplainable (moving, glossy)"),
    (mstd, "M_std: removed"), (net_flag, "Depth-CNN M_e < 0.5 (shipped network)"),
]
fig, ax = plt.subplots(4, 2, figsize=(12, 6.2))
for a, (img, title) in zip(ax.ravel(), panels):
    a.imshow(img, cmap=None if img.ndim == 3 else "gray")
    a.set_title(title, fontsize=9)
    a.set_axis_off()
show(fig)

# %% [markdown]
# Precision and recall over every pair of this sequence (pooled), the same numbers the
# `mask-quality` preset reports with intervals over seeds:

# %%
vq = pool([pair_mask_counts(vseq, j, D_MAX_M, explainers) for j in range(1, FRAMES)])
for key, c in vq.items():
    r = rates(c)
    print(f"{key:42s} flagged {c['flagged']:6d}  true {c['truth']:6d}  precision {r['precision']:.2f}  recall {r['recall']:.2f}")

# %% [markdown]
# Where each mask helps and where it fails, on this variant:
# * **$M_o$ with $d_m = 5$ m** now fires: the strips beside the posts, where a parked car or van
#   1-4 m behind a post was hidden in the previous frame, are flagged, and most of what it flags is
#   truly occluded.  It still misses every occlusion farther than 5 m (behind the far poles and
#   trees), which is most of the occluded pixels.
# * **$M_o$ without $d_m$** finds nearly all occlusions, and also flags depth-edge blends and the
#   moving objects (the warp at the camera's pose puts them in the wrong place).
# * **$M_{std}$** removes the largest errors: high-contrast edges, occlusion strips and the
#   outlines of moving objects, but not the interior of a uniformly coloured car, so its recall of
#   moving pixels is low.
# * **The shipped Depth-CNN's $M_e$** was trained on the plain street (seeds 1-3, no traffic); read
#   its row as what a network that has never seen crossing pedestrians does with them.

# %% [markdown]
# ## Explainability against ground truth (paper, Figure 5)
#
# In the paper, the Depth-CNN's explainability output $M_e \in (0, 1)$ is low on moving cars and
# other pixels the rigid warp cannot explain, and multiplying the error by it removes them.  The
# renderer gives the **exact** version: static, Lambertian pixels with geometry.  Below: the
# residual error at the *true* pose (what no pose can fix), the ground-truth $M_e$, the truncation
# $M_{std}$ at the true pose, and the total weight $M_o M_e M_{std}$ that enters the energy.

# %%
cfg = DOCConfig(d_max=float("inf"))
w_all = warp_term(prev, cur, T, K, cfg.terms)
w_plain = warp_term(prev, cur, T, K, EnergyTerms(loss="l1_truncated", occlusion=False, explainability=False))
valid = w_all.valid[0, 0].numpy()
residual = (w_all.error * w_all.valid)[0, 0].numpy()
me = p.explain_cur[0, 0].numpy()
panels = [
    (residual, "residual |I - I'| at the true pose", "inferno"),
    (me, "ground-truth M_e (black: moving cars, sky)", "gray"),
    (w_plain.weight[0, 0].numpy(), "M_std at the true pose (kept = white)", "gray"),
    (w_all.weight[0, 0].numpy(), "M_o M_e M_std: pixels in the energy", "gray"),
]
fig, ax = plt.subplots(2, 2, figsize=(11, 3.5))
for a, (img, title, cmap) in zip(ax.ravel(), panels):
    a.imshow(img, cmap=cmap, vmin=0, vmax=0.3 if cmap == "inferno" else 1)
    a.set_title(title, fontsize=9)
    a.set_axis_off()
show(fig)
dyn = np.asarray(seq.dynamic_mask(PAIR), bool) & valid
print(f"mean residual on moving-car pixels {residual[dyn].mean():.3f}, on static pixels {residual[valid & ~dyn].mean():.3f}")
print(f"moving-car pixels removed by M_std alone: {np.mean(w_plain.weight[0, 0].numpy()[dyn] == 0):.0%}; by M_e: {np.mean(me[dyn] == 0):.0%}")

# %% [markdown]
# At this resolution the cars' residual is hardly larger than the background's: a car is small
# and nearly uniform in colour, so even where its motion displaces it the warp still samples
# "car".  The truncation therefore keeps almost all of its pixels; only the ground-truth $M_e$
# removes them all.  A moving object that is textured, or large in the image, leaves a large
# residual, and then a wrong pose that "explains" its motion can have a lower energy than the true
# pose; that is the failure $M_e$ prevents.
#
# ## Does it matter for the correction?
#
# A small convergence study (`docvo.study`, lesson 4 explains it): the same seeded table of pose
# perturbations corrected with each mask setting.  Success means a final error under 0.1 deg and
# 2 cm.  With so few trials the numbers are noisy; the `masks` preset (`docvo study --preset masks`)
# runs the full version.

# %%
table = make_table(rotation_deg=(1.0, 2.0), translation_m=(0.05, 0.1), trials=TRIALS, seed=SEED)
base = DOCConfig()
configs = {
    "no mask": replace(base, occlusion_mask=False, explainability_mask=False),
    "occlusion printed, no d_m": replace(base, occlusion_form="printed", explainability_mask=False, d_max=float("inf")),
    "occlusion compensated, no d_m": replace(base, explainability_mask=False, d_max=float("inf")),
    "explainability (gt)": replace(base, occlusion_mask=False),
    "both (paper, d_m = 5)": base,
    "both, no d_m": replace(base, d_max=float("inf")),
}
records = [run_trials(p, table, c, label=name) for name, c in configs.items()]
summary = summarise(records, SuccessCriterion())
print(f"{len(table)} perturbations per setting")
print(f"{'setting':32s} {'success':>8s} {'median final rot (deg)':>22s} {'median final trans (cm)':>24s}")
for name, s in summary.items():
    print(f"{name:32s} {s['success_rate']:8.0%} {s['median_final_rot_deg']:22.3f} {100 * s['median_final_trans_m']:24.2f}")

# %% [markdown]
# On one pair and a few trials the differences are small and noisy: moving cars and occlusions
# cover only a few percent of the pixels here, and the truncation already removes the largest
# errors.  Read the rows as a recipe for the experiment, not as its result; the masks matter more
# with larger moving objects, nearer occluders, or estimated depth.
#
# **Summary.** Use the motion-compensated occlusion test: the printed one compares depths of two
# different cameras and, under forward motion, masks visible pixels in the backward warp.  The
# paper's $d_m = 5$ m switches the occlusion mask off for nearly the whole of a street scene.  The
# explainability mask is what removes moving objects; the truncation only removes their outlines.

# %% [markdown]
# **Try it.** Set `VARIANT = "street-traffic"`: cars overtake and pedestrians cross, but there are
# no near posts.  Expected: the exact occlusion within 5 m is almost empty, so `M_o` with
# `d_m = 5 m` has nearly nothing to find, while the dynamic pixels (about 12 % of the image in the
# mask-quality study) are what `M_std` and the network's `M_e` have to catch.
