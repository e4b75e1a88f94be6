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
# # 8. Test your own method: from an empty file to a basin plot against DOC
#
# The testbed is not only for DOC.  Any pose-correction method can be run through the same
# rendered problems, property suite and studies, with the same exact ground truth, intervals and
# figures, as long as it speaks docvo's **method interface** (`docvo.correction.method_interface`):
#
# * a `name` (its row label) and a `kind`, `"pair"` or `"triplet"`;
# * `__call__(problem) -> MethodResult`.  A pair problem (`PairInput`) holds the two images
#   `(1, 3, H, W)`, their depths `(1, 1, H, W)` in metres, `K (3, 3)` and `B` initial poses
#   `T_init (B, 4, 4)` of `T_prev_cur` (current camera into the previous one, OpenCV axes); the
#   result holds the `B` refined poses and, optionally, every iterate.
#
# DOC and DOC+ are methods of this interface too (`docvo.correction.doc_methods`): studies and
# sequence runs call them exactly as they call yours.  This lesson writes a method in a file of
# its own, checks it against the packaged property suite, and runs the basin study on it beside
# DOC.

# %% tags=["parameters"]
import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the machine may be shared: one thread each
import torch

torch.set_num_threads(1)

SIZE = (208, 64)          # (W, H) of the rendered problems
SEEDS = (5, 6)            # study seeds (held out from the demo's 0 and the networks' 1-4)
TRIALS = 1                # perturbations per magnitude, pair and cell (the preset's default is 8)
PAIRS = (2, 3)            # the frame pairs (i - 1, i) of each cell the basin study corrects
SUITE_EXAMPLES = 3        # hypothesis examples per property (the suite's default is 6)
# Rendered problems are cached on disk; this lesson keeps its cache beside it.
os.environ.setdefault("DOCVO_RENDER_CACHE", os.path.abspath("render-cache"))

# %%
import warnings

warnings.filterwarnings("ignore", message="IProgress not found")  # tqdm.auto without ipywidgets
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from IPython.display import Image, Markdown, display

from docvo import MethodResult, PairInput, make_method
from docvo.geometry.se3 import relative_pose_error
from docvo.study.cases import pair_from_sequence
from docvo.testing.rendered import RenderedPair, rendered_sequence

# %% [markdown]
# ## 1. The smallest method: do nothing
#
# Start from an empty file, `my_method.py`, with a method that returns its initial poses.  It is
# useless as a correction, but it is a valid method, and a useful baseline: every study row should
# beat it.  (The notebook writes the file so that it runs anywhere; in your project it is simply
# a file you edit.)

# %%
Path("my_method.py").write_text('''\
"""My pose-correction methods (docvo's method interface, docvo.correction.method_interface)."""

from docvo.correction.method_interface import MethodResult, PairInput


class DoNothing:
    name = "do nothing"
    kind = "pair"

    def __call__(self, p: PairInput) -> MethodResult:
        return MethodResult(T=p.T_init.clone())
''')

# %% [markdown]
# A method is named by an **import path**, `path/to/file.py:Name` or `package.module:Name`, so
# that every process of a distributed study can import it by itself.  `make_method` resolves the
# path and checks that the object is a method (a name, a kind, callable); a typo gets an error that
# lists what the module does have.
#
# A rendered problem is a frame pair with exact depth and the true pose, plus a perturbation
# `delta` of that pose (rotation vector in rad, translation in m, applied as `T_gt exp(delta)`).
# `rendered_sequence` renders a sequence once and caches it on disk; the property suite below draws
# such problems at random with the hypothesis strategy `rendered_pairs`.  Here one is built by
# hand: 0.5 deg of rotation and 2 cm of translation off the truth.

# %%
nothing = make_method("my_method.py:DoNothing")
try:
    make_method("my_method.py:DoNothingg")
except Exception as e:  # the message names the module's public names
    print(type(e).__name__, ":", e)

axis = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
delta = (*np.radians(0.5) * axis, *0.02 * np.array([0.6, 0.0, 0.8]))
seq = rendered_sequence("street", SEEDS[0], 4, SIZE)
pair = RenderedPair("street", SEEDS[0], 2, pair_from_sequence(seq, 2, explain="gt"), tuple(float(v) for v in delta))
print(pair)


def errors(T, pair):
    """Rotation (deg) and translation (cm) error of each pose in ``T (B, 4, 4)``."""
    r, t = relative_pose_error(T.double(), pair.problem.T_gt.double().expand(len(T), 4, 4))
    return np.degrees(r.numpy()), 100 * t.numpy()


print("do nothing: rotation %.3f deg, translation %.2f cm" % tuple(e[0] for e in errors(nothing(pair.input()).T, pair)))

# %% [markdown]
# ## 2. A real method: DOC's energy, minimised by Rprop
#
# Now a method worth testing.  It keeps the paper's energy (`doc_energy`: the masked, truncated
# photometric errors of the forward and backward warps) but replaces Adam by **Rprop**, which, like
# Adam, steps by the sign of the gradient rather than its size, and adapts each coordinate's step:
# it grows by 1.2 while the sign stays and halves when it flips.  It also keeps the **best
# iterate**, as DOC does: an optimiser that may overshoot must not return a worse pose than its
# start.  It works on all `B` hypotheses at once (the energy is `(B,)`, one per hypothesis) and
# returns every iterate, so the study can draw error-per-iteration curves for it.

# %%
Path("my_method.py").write_text(Path("my_method.py").read_text() + '''

import torch

from docvo.correction.config import DOCConfig
from docvo.correction.energy import doc_energy, prepare_frame
from docvo.correction.problem import pair_problem
from docvo.geometry.se3 import pose_exp, pose_log


class RpropDOC:
    """DOC's pair energy minimised by torch.optim.Rprop for ``iterations`` steps from ``step``."""

    name = "Rprop"
    kind = "pair"

    def __init__(self, iterations: int = 20, step: float = 5e-3) -> None:
        self.iterations, self.step = iterations, step

    def __call__(self, p: PairInput) -> MethodResult:
        B = p.batch
        K = p.K.float().expand(B, 3, 3)
        frames = [prepare_frame(p.image_prev, p.depth_prev, K), prepare_frame(p.image_cur, p.depth_cur, K)]
        xi = pose_log(p.T_init.double()).float().requires_grad_()      # (B, 6): rotation vector, translation
        opt = torch.optim.Rprop([xi], lr=self.step, step_sizes=(1e-6, 0.05))
        iterates, losses = [], []
        for k in range(self.iterations + 1):
            opt.zero_grad()
            e = doc_energy(pair_problem(), xi, frames, K, DOCConfig().terms)   # (B,)
            iterates.append(xi.detach().clone())
            losses.append(e.detach())
            if k < self.iterations:
                e.sum().backward()      # the hypotheses are independent: one backward for all
                opt.step()
        losses = torch.stack(losses)                                     # (N + 1, B)
        history = pose_exp(torch.stack(iterates).double())               # (N + 1, B, 4, 4)
        history[0] = p.T_init.double()                                   # the start, exactly
        best = torch.nan_to_num(losses, nan=float("inf")).argmin(0)      # keep the best iterate
        return MethodResult(T=history[best, torch.arange(B)], history=history, loss_history=losses,
                            best_iteration=best, fell_back=best == 0)
''')

rprop = make_method("my_method.py:RpropDOC")
doc = make_method("doc")
for m in (nothing, rprop, doc):
    rot, trans = errors(m(pair.input()).T, pair)
    print(f"{m.name:>10}: rotation {rot[0]:.3f} deg, translation {trans[0]:.2f} cm")

# %% [markdown]
# Both corrections move this start toward the truth; whether one is better than the other cannot be
# read off one problem.  The next two steps test the method on many.

# %% [markdown]
# ## 3. The packaged property suite
#
# `docvo.testing.method_suite` checks three properties any pair method should have on the
# rendered street with exact depth (`docvo/testing/method_properties.py`):
#
# 1. started at the truth, it stays within 0.1 deg and 2 cm of it;
# 2. it never returns a pose whose DOC energy is above its start's;
# 3. a rotation-only start of 0.25-0.5 deg ends with at most half its rotation error.
#
# It runs from the command line exactly as below (`--docvo-method` comes with docvo's pytest
# plugin).  A failing property is reported with the drawn problem that breaks it.

# %%
def suite(spec: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "DOCVO_SUITE_EXAMPLES": str(SUITE_EXAMPLES)}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "--color=no", "-p", "no:cacheprovider", "--pyargs",
                           "docvo.testing.method_suite", "--docvo-method", spec],
                          capture_output=True, text=True, env=env)


broken = suite("my_method.py:DoNothing")
print("exit status", broken.returncode)
assert broken.returncode == 1, broken.stdout[-3000:] + broken.stderr[-2000:]   # 1: a test failed
print("\n".join(l for l in broken.stdout.splitlines() if "RenderedPair(" in l or "reduced a" in l or "passed" in l or "failed" in l))

# %% [markdown]
# The do-nothing method passes the first two properties (it never moves, so it keeps the truth and
# never raises the energy) and fails the third, with the drawn problem that shows it.  That is the
# point of stating properties: each catches a different way to be wrong.  Rprop:

# %%
ok = suite("my_method.py:RpropDOC")
print("exit status", ok.returncode, "|", (ok.stdout or ok.stderr).strip().splitlines()[-1])
assert ok.returncode == 0, ok.stdout[-3000:] + ok.stderr[-2000:]

# %% [markdown]
# ## 4. The basin study, side by side with DOC
#
# The basin preset corrects a fixed, seeded table of perturbations (rotation only, translation only
# and both, from 0.1 deg and 1 cm to 5 deg and 50 cm) on every (scene, seed) cell, and reports the
# frequency of convergence per size with intervals over the seeds.  `methods=` adds your method's
# row beside the preset's own (DOC with the paper's settings first, the reference of every paired
# comparison); from the command line it is
#
#     docvo study --preset basin --method my_method.py:RpropDOC --seeds 5-12
#
# Here two seeds and one trial per size and pair keep it to about a minute (`workers=0`: in this process).

# %%
from docvo import run_preset
from docvo.study.execution import Execution
from docvo.study.settings import PresetSettings, StudyScene

settings = PresetSettings(scene=StudyScene(frames=4, size=SIZE, pair_frames=PAIRS), seeds=SEEDS, trials=TRIALS,
                          methods=("my_method.py:DoNothing", "my_method.py:RpropDOC"), progress=False)
run_preset("basin", "basin", settings, Execution(workers=0, progress=False))
summary = json.loads(Path("basin/summary.json").read_text())
print("rows:", ", ".join(summary["configurations"]))
print("failures:", summary["method_failures"])
display(Image("basin/convergence_frequency.png", width=900))

# %% [markdown]
# Every row was run on the same table in the same cells.  `basin/summary.md` has the success rates
# with intervals and the paired differences against DOC; the rows here:

# %%
lines = Path("basin/summary.md").read_text().splitlines()
start = next(i for i, l in enumerate(lines) if l.startswith("|"))
display(Markdown("\n".join(lines[start:start + 2 + len(summary["configurations"])])))

# %% [markdown]
# **Reading it.** The do-nothing row converges only where the start is already inside the success
# thresholds (0.1 deg, 2 cm): the smallest sizes.  Rprop and DOC share the energy, so they share its
# basin; what differs is how far each optimiser travels in 20 steps.  With two seeds and one trial
# per size the intervals are wide: before you claim one method beats another, run more seeds
# (`--seeds 5-20`) and the preset's 8 trials, and read the paired differences, not the means.
# `basin/timings.json` has the other half of the comparison: Rprop evaluates the energy and its
# gradient through autograd, several times slower per iteration than DOC's fused kernels.
#
# **Try it.** Give `RpropDOC` 60 iterations (`RpropDOC(iterations=60)` in a factory function, or
# change the default in the file) and rerun the last two cells.  Expected: the success rate at the
# 1-2 deg and 10-20 cm sizes rises (Rprop's steps grow by 1.2 per step while the sign holds, so
# more steps travel much farther), at three times the time per hypothesis (`basin/timings.json`).
# (Measured with two trials per size on these seeds: 48 % of the table at 20 iterations, 88 % at
# 60, against DOC's 41 % and, with 60 iterations, 90 %.)
# The study notices the changed file: it recomputes because the method's source is part of every
# cell's digest.
