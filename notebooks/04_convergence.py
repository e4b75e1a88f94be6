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
# # 4. Convergence: basins, Adam learning rates, per-iteration curves
#
# From how far off can DOC start and still reach the true pose in its 20 Adam iterations?  The
# answer depends on the energy (how far its basin of attraction reaches) *and* on the optimiser
# (how far 20 steps can travel).  This lesson measures both with the Baker-Matthews protocol:
#
# 1. a **fixed, seeded table** of pose perturbations $\delta = (r, t)$, $|r|$ = a given angle or
#    $|t|$ = a given distance along random directions, applied as $T_{init} = T_{gt} \exp(\delta)$;
# 2. every method or setting corrects the **same** table (batched: one tensor of hypotheses);
# 3. the **frequency of convergence** (fraction of trials whose final error is under a threshold)
#    against the perturbation size, separately for rotation and translation, and the error per
#    iteration.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (208, 64)                             # (W, H)
FRAMES = 4
PAIRS = (2, 3)                               # pairs (i - 1, i) the trials are run on
SEED = 0
TRIALS = 6                                   # perturbations per magnitude (the presets use more)
ROTATION_DEG = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0)
TRANSLATION_M = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2)
LEARNING_RATES = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2)

# %%
import warnings

warnings.filterwarnings("ignore", message="IProgress not found")  # tqdm.auto without ipywidgets
import matplotlib.pyplot as plt
import numpy as np
from dataclasses import replace

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair
from docvo.geometry.se3 import pose_exp, relative_pose_error
from docvo.study.perturbations import make_table
from docvo.study.settings import StudyScene, render_study_sequence
from docvo.study.cases import pair_from_sequence
from docvo.study.report import summarise
from docvo.study.success import SuccessCriterion
from docvo.study.trials import energy_minimum, run_trials
from docvo.viz.figures import show_figure as show



# %% [markdown]
# ## Problems and the perturbation table
#
# Pairs of a rendered street with exact depth (so the energy's minimum is at the true pose, up to
# resolution effects), and one table shared by everything below.

# %%
seq = render_study_sequence(StudyScene(frames=FRAMES, size=SIZE, seed=SEED, scene_params={"texture_size": 256}))
problems = [pair_from_sequence(seq, i) for i in PAIRS]
table = make_table(ROTATION_DEG, TRANSLATION_M, trials=TRIALS, seed=SEED)
criterion = SuccessCriterion()
print(f"{len(table)} perturbations x {len(problems)} pairs; success: final error < {criterion.rot_deg} deg and < {100 * criterion.trans_m:g} cm")
for p in problems:
    r, t = energy_minimum(p, DOCConfig())
    print(f"{p.name}: the energy's own minimum is {r:.4f} deg, {100 * t:.2f} cm from the true pose")

# %% [markdown]
# The energy's own minimum sits well inside the success threshold, so a failure below is the
# optimiser's, not the energy's bias.
#
# ## Adam moves about `lr` per coordinate per step
#
# DOC optimises the 6-vector $\xi = (r, t)$ of $T$ with Adam.  With gradient $g_k$ at step $k$,
# $$m_k = \beta_1 m_{k-1} + (1-\beta_1) g_k,\qquad v_k = \beta_2 v_{k-1} + (1-\beta_2) g_k^2,$$
# $$\hat m_k = \frac{m_k}{1-\beta_1^k},\quad \hat v_k = \frac{v_k}{1-\beta_2^k},\qquad
# \xi_{k} = \xi_{k-1} - \text{lr}\, \frac{\hat m_k}{\sqrt{\hat v_k} + \epsilon}\quad\text{(per coordinate).}$$
# While a coordinate's gradient keeps its sign, $\hat m_k \approx g$ and $\sqrt{\hat v_k} \approx |g|$,
# so the step is $\approx \text{lr}$ **whatever the gradient's size**: Adam normalises the scale away.
# That makes the rate easy to read: `lr` = 5e-3 means about 5 mrad (0.29 deg) of rotation and 5 mm
# of translation per coordinate per iteration, and after $N$ iterations a coordinate has moved at most
# about
# $$|\Delta \xi_j| \lesssim N \cdot \text{lr} = 20 \times 0.005 = 0.1 \;\; (5.7^\circ \text{ or } 10\ \text{cm}).$$
# In practice less: near the minimum the gradient's sign flips, $\hat m$ shrinks and the steps
# shrink with it, and the momentum makes the first steps overshoot.  Here is one trial's steps:

# %%
cfg = DOCConfig()
one = make_table(rotation_deg=(2.0,), trials=1, seed=SEED)   # one 2-degree perturbation
p = problems[0]
T0 = one.apply(p.T_gt.double()).float()
res = refine_pair(p.image_prev, p.image_cur, p.depth_prev, p.depth_cur, p.K, T0, cfg)
rot_err = np.degrees(relative_pose_error(pose_exp(res.xi_history[:, 0].double()), p.T_gt.double())[0].numpy())
steps = (res.xi_history[1:, 0] - res.xi_history[:-1, 0]).abs().numpy()   # (N, 6)
fig, ax = plt.subplots(1, 2, figsize=(11, 2.6))
for j, name in enumerate(("r_x", "r_y", "r_z", "t_x", "t_y", "t_z")):
    ax[0].plot(np.arange(1, len(steps) + 1), steps[:, j], "o-", ms=3, label=name)
ax[0].axhline(cfg.lr, color="k", ls=":", label="lr")
ax[0].set(xlabel="iteration", ylabel="|step| per coordinate", yscale="log", title="Adam steps are about lr, then shrink")
ax[0].legend(fontsize=7, ncol=2)
ax[1].plot(rot_err, "o-", ms=3)
ax[1].set(xlabel="iteration", ylabel="rotation error (deg)", title="the same trial: 2 deg start")
show(fig)

# %% [markdown]
# ## Basins: frequency of convergence against perturbation size
#
# The default `DOCConfig` (20 iterations, lr 5e-3), and two ways of stretching the iteration
# budget: 60 iterations, and a 4x larger rate for the translation coordinates only
# (`lr_translation`).

# %%
base = DOCConfig()
settings = {
    "DOC (20 it, lr 5e-3)": base,
    "DOC, 60 iterations": replace(base, iterations=60),
    "DOC, lr_t = 4 lr": replace(base, lr_translation=4 * base.lr),
}
records = [run_trials(p, table, c, label=name) for name, c in settings.items() for p in problems]
summary = summarise(records, criterion)


def rate_table(summary, kind):
    labels = list(summary)
    mags = sorted({r["magnitude"] for r in summary[labels[0]]["by_magnitude"] if r["kind"] == kind})
    unit = "deg" if kind == "rotation" else "m"
    print(f"{kind} perturbation ({unit})".ljust(24) + "".join(f"{m:>8g}" for m in mags))
    for label in labels:
        rates = {r["magnitude"]: r["success_rate"] for r in summary[label]["by_magnitude"] if r["kind"] == kind}
        print(label.ljust(24) + "".join(f"{rates[m]:8.0%}" for m in mags))
    return mags


fig, ax = plt.subplots(1, 2, figsize=(11, 2.8))
for a, kind in zip(ax, ("rotation", "translation")):
    mags = rate_table(summary, kind)
    print()
    for label, s in summary.items():
        rows = [r for r in s["by_magnitude"] if r["kind"] == kind]
        a.plot([r["magnitude"] for r in rows], [r["success_rate"] for r in rows], "o-", label=label)
    a.set(xscale="log", xlabel=f"{kind} perturbation ({'deg' if kind == 'rotation' else 'm'})",
          ylabel="frequency of convergence", ylim=(-0.05, 1.05))
ax[0].legend(fontsize=8)
show(fig)

# %% [markdown]
# The default converges reliably from small perturbations (up to about half a degree and a
# centimetre here) and the frequency falls with the size.  Tripling the iterations, with the same
# energy and the same rate, converges from several times farther: **the iteration budget, not the
# energy, limits the basin** at these sizes.  A 4x translation rate widens the translation basin
# but costs some rotation trials: translation is the weak direction (forward translation moves the
# image little at low resolution, and a translation along $x$ looks almost like a rotation about
# $y$), and a fast translation drags the rotation along that valley.
#
# ## Adam learning rates
#
# The paper does not give its correction rate.  The same table over a grid of rates (`docvo study
# --preset lr` runs the full grid, chooses a rate on tuning seeds and reports every rate on
# held-out seeds; docvo's default 5e-3 came from it):

# %%
lr_records = [run_trials(p, table, DOCConfig(lr=lr), label=f"lr={lr:g}") for lr in LEARNING_RATES for p in problems]
lr_summary = summarise(lr_records, criterion)
print(f"{'rate':10s} {'success':>8s} {'median final rot (deg)':>23s} {'median final trans (cm)':>24s}")
for label, s in lr_summary.items():
    print(f"{label:10s} {s['success_rate']:8.0%} {s['median_final_rot_deg']:23.3f} {100 * s['median_final_trans_m']:24.2f}")
print()
_ = rate_table(lr_summary, "rotation")
print()
_ = rate_table(lr_summary, "translation")

# %% [markdown]
# Small rates are accurate but cannot travel far in 20 steps: at 1e-3 a coordinate moves at most
# $20 \times 10^{-3}$ rad = 1.1 deg, and indeed no 2-degree trial converges.  Large rates travel far
# but overshoot and end with a larger final error, because Adam's step only shrinks as fast as its
# momentum decays.  With this small table the rates 1e-3 to 5e-3 are within noise of each other
# overall (one scene, one seed: no interval here); 5e-3 reaches farthest in rotation.  The project's
# `lr` campaign chose it on eight tuning seeds and confirmed it on eight held-out ones (the comment
# on `docvo.correction.config.DEFAULT_LR` gives its numbers with their intervals).
#
# ## Per-iteration curves
#
# Median error per iteration, over the 1-degree rotation trials and the 5 cm translation trials:

# %%
fig, ax = plt.subplots(1, 2, figsize=(11, 2.8))
for lr in LEARNING_RATES:
    recs = [r for r in lr_records if r.label == f"lr={lr:g}"]
    sel_r = [(r.table.kind == "rotation") & (r.table.rot_deg == 1.0) for r in recs]
    sel_t = [(r.table.kind == "translation") & (r.table.trans_m == 0.05) for r in recs]
    rot = np.concatenate([r.rot_err_deg[:, s] for r, s in zip(recs, sel_r)], axis=1)
    trans = np.concatenate([r.trans_err_m[:, s] for r, s in zip(recs, sel_t)], axis=1)
    ax[0].plot(np.median(rot, axis=1), label=f"lr {lr:g}")
    ax[1].plot(100 * np.median(trans, axis=1), label=f"lr {lr:g}")
ax[0].set(xlabel="iteration", ylabel="rotation error (deg)", yscale="log", title="start: 1 deg rotation")
ax[1].set(xlabel="iteration", ylabel="translation error (cm)", yscale="log", title="start: 5 cm translation")
ax[0].axhline(criterion.rot_deg, color="k", ls=":", lw=0.8)
ax[1].axhline(100 * criterion.trans_m, color="k", ls=":", lw=0.8)
ax[0].legend(fontsize=8)
show(fig)

# %% [markdown]
# The curves show the trade-off directly.  In rotation the smallest rate descends steadily (steps
# of about `lr`) and only just arrives by iteration 20; the middle rates arrive in about ten steps
# and then wander near the minimum; the largest overshoots (its first steps are more than a degree
# per coordinate) and oscillates.  In translation no rate gets from 5 cm to the 2 cm threshold in 20
# iterations on average; this is the weakly observable direction, and the reason for
# `lr_translation`.  Twenty iterations is the paper's budget for 8 FPS on a GPU; within it, the rate
# decides the basin.
#
# **Summary.** Adam's step is about `lr` per coordinate regardless of the gradient's scale, so
# $N \cdot \text{lr}$ bounds how far a correction can travel; 20 iterations at 5e-3 cover a few
# tenths of a degree and about a centimetre reliably.  Wider basins need more iterations, a larger
# (translation) rate at some cost in final accuracy, or a better initial pose.

# %% [markdown]
# **Try it.** Set `TRIALS = 2` in the first cell and rerun.  Expected: the curves keep their
# shape but turn coarser (each rate is now a share of a few trials).  Note what does *not* appear:
# an interval.  Every trial here shares one rendered scene and seed, so more trials sharpen the
# estimate for *this* scene only; how the rate varies from scene to scene is what a verdict must
# cover, and only more (scene, seed) cells measure it.  This is why the presets run 16 seeds and
# put their intervals over cells (`docs/CONVENTIONS.md`, *The cell is the unit*).
