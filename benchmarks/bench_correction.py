"""Speed of the online correction against straightforward references, on the same inputs in one run.

Methods (20 Adam iterations each, float32, truncated L1 with the compensated occlusion mask, the
project's defaults):

* ``docvo fused``: :func:`docvo.correction.refine.refine_pair` / ``refine_triplet`` with ``backend="fused"``.
* ``docvo autograd``: the same with ``backend="autograd"`` (the project's reference path).
* ``reference``: written here the straightforward way, as Monodepth2's layers do it:
  ``BackprojectDepth`` / ``Project3D`` modules, ``grid_sample``, autograd, ``torch.optim.Adam``.
* ``kornia``: ``kornia.geometry.depth.warp_frame_depth`` for both warps, autograd, Adam (validity
  from the sampled source depth, as kornia returns zeros outside the image; no occlusion mask).

Reported: median milliseconds per Adam iteration over repetitions (a call's whole time, set-up
included, divided by the iterations), frames per second (one frame = one ``refine_*`` call), the
ratio of each method's time to ``docvo fused``, how far each method of the same energy ends from
``docvo fused`` (``max |xi - xi_fused|``; the script exits with status 1 above ``--tolerance``), and peak memory, measured for each method in a fresh
subprocess (one call at full size after a warm-up at a small size, so that kernels are compiled and
libraries loaded): the peak of the resident set (every allocator: torch, numpy, numba) sampled every
millisecond, over its size before the call (glibc told to map every allocation of 64 KiB or more on its own and to unmap it when freed,
so that the resident set follows live memory), and ``tracemalloc``'s peak (numpy and Python allocations only; torch's CPU allocator is
not traced).  Then batched trials (``B`` hypotheses for one image pair, the studies' workload)
against one problem at a time, in trial-iterations per second, and the whole pipeline
(:func:`docvo.vo.pipeline.run_sequence` on an analytic corridor sequence) per frame, with
ground-truth depth and noisy ground-truth initial poses (correction only) and with Depth-CNN and
Pose-CNN inference (untrained networks of the default size: the time, not the accuracy, is what
is measured).  Timings are wall clock; other processes on the machine inflate them, so the load
average is printed before and after every section: compare the ratios, which are measured
interleaved in the same run.

OpenMP's default wait policy lets idle worker threads spin; torch and numba each have such a pool.
On an idle machine that is the fastest setting for every method.  On a loaded 2-core machine
``OMP_WAIT_POLICY=PASSIVE`` (in the environment, before Python starts) made the fused path up to
3.5x faster, but torch's own operations (the references) about 2x slower at idle; the setting is
printed with the machine.

The ``optimizers`` section (not in the default sections) times Adam, Gauss-Newton and
Levenberg-Marquardt on the fused backend with 1 and 3 pyramid levels, at 416x128 and 832x256,
with one thread and with two: set-up (a call of 0 iterations), milliseconds per iteration
(``(call(20) - call(0)) / 20``, an iteration at every level), per call, the ratio per iteration to
Adam and, for 3 levels, the ratio of a call to the 1-level call; then where a Gauss-Newton call's
time goes (cProfile) and what each pyramid level costs (:func:`level_costs`: set-up, the start's
energy, one iteration, against the level's share of the pixels).

Run: ``.venv/bin/python benchmarks/bench_correction.py`` (``--quick`` for a smoke run).
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import sys
import time
from typing import Callable

import torch
import torch.nn.functional as F

import docvo
from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp, pose_inverse, pose_log
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes
from docvo.synthetic.corridor import corridor_sequence

ITERS = 20
LR = DOCConfig().lr


# ----------------------------------------------------------------------------- scenes


def scene(name: str, H: int, W: int) -> dict:
    """Three consecutive frames (float32, batch 1), ``K``, the true relative poses, and a
    perturbed initial ``T_prev_cur`` (0.5 deg, 3 cm off)."""
    if name == "two-planes":
        K = default_intrinsics(H, W)
        xi = torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.4], dtype=torch.float64)
        poses = [pose_exp(xi * i) for i in range(3)]
        frames = [render_planes(two_planes(seed=0), T, K, H, W)[:2] for T in poses]
        images = [f[0][None].float() for f in frames]
        depths = [f[1][None].float() for f in frames]
    elif name == "corridor":
        seq = corridor_sequence(n_frames=3, size=(W, H), seed=0)
        K = torch.from_numpy(seq.K)
        poses = [torch.from_numpy(seq.poses[i]) for i in range(3)]
        images = [torch.from_numpy(seq.image(i)).permute(2, 0, 1)[None].contiguous() for i in range(3)]
        depths = [torch.from_numpy(seq.depth(i))[None, None] for i in range(3)]
    else:
        raise ValueError(name)
    T10 = pose_inverse(poses[0]) @ poses[1]
    T21 = pose_inverse(poses[1]) @ poses[2]
    delta = torch.tensor([0.006, -0.004, 0.003, 0.02, -0.015, 0.015], dtype=torch.float64)
    return {
        "images": images, "depths": depths, "K": K.float(),
        "T10": T10.float()[None], "T21_init": (T21 @ pose_exp(delta)).float()[None],
    }


# ----------------------------------------------------------------------------- references


class BackprojectDepth(torch.nn.Module):
    """Monodepth2's layer: depth ``(B, 1, H, W)`` -> homogeneous points ``(B, 4, H*W)``."""

    def __init__(self, B: int, H: int, W: int) -> None:
        super().__init__()
        v, u = torch.meshgrid(torch.arange(H, dtype=torch.float32), torch.arange(W, dtype=torch.float32), indexing="ij")
        self.pix = torch.stack([u.reshape(-1), v.reshape(-1), torch.ones(H * W)], 0)[None].expand(B, 3, H * W)
        self.ones = torch.ones(B, 1, H * W)

    def forward(self, depth: torch.Tensor, inv_K: torch.Tensor) -> torch.Tensor:
        cam = (inv_K @ self.pix) * depth.reshape(depth.shape[0], 1, -1)
        return torch.cat([cam, self.ones], 1)


class Project3D(torch.nn.Module):
    """Monodepth2's layer with this project's sampling convention (``align_corners=True``,
    ``2u/(W-1) - 1``): points ``(B, 4, N)`` -> grid ``(B, H, W, 2)`` and source-frame ``z``."""

    def __init__(self, B: int, H: int, W: int, eps: float = 1e-3) -> None:
        super().__init__()
        self.B, self.H, self.W, self.eps = B, H, W, eps

    def forward(self, points: torch.Tensor, K: torch.Tensor, T: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        P = (K @ T[:, :3, :]) @ points
        z = P[:, 2:3]
        uv = P[:, :2] / z.clamp_min(self.eps)
        grid = torch.stack([uv[:, 0] / (self.W - 1) * 2 - 1, uv[:, 1] / (self.H - 1) * 2 - 1], -1)
        return grid.reshape(self.B, self.H, self.W, 2), z.reshape(self.B, 1, self.H, self.W)


def _truncated_l1(warped: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """Mean over valid pixels of the L1 error below mean + std (statistics detached)."""
    err = (warped - target).abs().mean(1, keepdim=True)
    w = valid.float()
    n = w.flatten(1).sum(1).clamp_min(1)
    with torch.no_grad():
        mean = (err * w).flatten(1).sum(1) / n
        std = ((((err - mean[:, None, None, None]) ** 2) * w).flatten(1).sum(1) / n).sqrt()
        keep = w * (err < (mean + std)[:, None, None, None])
    return (err * keep).flatten(1).sum(1) / n


def _occlusion(depth_src_sampled: torch.Tensor, z: torch.Tensor, depth_tgt: torch.Tensor) -> torch.Tensor:
    return (depth_src_sampled > z * 0.98) | (depth_tgt > 5.0)


def reference_pair(img_p, img_c, dep_p, dep_c, K, T0) -> torch.Tensor:
    """Straightforward DOC: Monodepth2 layers + grid_sample + autograd + torch.optim.Adam."""
    B, _, H, W = T0.shape[0], *img_p.shape[1:]
    img_p, img_c, dep_p, dep_c = (x.expand(B, -1, -1, -1) for x in (img_p, img_c, dep_p, dep_c))
    Kb = K.expand(B, 3, 3)
    backproject, project = BackprojectDepth(B, H, W), Project3D(B, H, W)
    with torch.no_grad():
        pts_c, pts_p = backproject(dep_c, torch.linalg.inv(Kb)), backproject(dep_p, torch.linalg.inv(Kb))
    src_p, src_c = torch.cat([img_p, dep_p], 1), torch.cat([img_c, dep_c], 1)
    xi = pose_log(T0).detach().clone().requires_grad_(True)
    opt = torch.optim.Adam([xi], lr=LR)

    def direction(src, tgt_img, tgt_dep, pts, T):
        grid, z = project(pts, Kb, T)
        inside = (grid.abs() <= 1).all(-1)[:, None]
        valid = (tgt_dep > 0) & (z > 1e-3) & inside
        s = F.grid_sample(src, grid, mode="bilinear", padding_mode="zeros", align_corners=True)
        valid = valid & _occlusion(s[:, 3:].detach(), z.detach(), tgt_dep)
        return _truncated_l1(s[:, :3], tgt_img, valid)

    for _ in range(ITERS):
        T = pose_exp(xi)
        loss = direction(src_p, img_c, dep_c, pts_c, T) + direction(src_c, img_p, dep_p, pts_p, pose_inverse(T))
        opt.zero_grad()
        loss.sum().backward()
        opt.step()
    return xi.detach()


def kornia_pair(img_p, img_c, dep_p, dep_c, K, T0) -> torch.Tensor:
    """DOC with ``kornia.geometry.depth.warp_frame_depth`` for both warps, autograd, Adam."""
    from kornia.geometry.depth import warp_frame_depth

    B = T0.shape[0]
    img_p, img_c, dep_p, dep_c = (x.expand(B, -1, -1, -1) for x in (img_p, img_c, dep_p, dep_c))
    Kb = K.expand(B, 3, 3)
    src_p, src_c = torch.cat([img_p, dep_p], 1), torch.cat([img_c, dep_c], 1)
    xi = pose_log(T0).detach().clone().requires_grad_(True)
    opt = torch.optim.Adam([xi], lr=LR)

    def direction(src, tgt_img, tgt_dep, T):
        s = warp_frame_depth(src, tgt_dep, T, Kb)
        valid = (tgt_dep > 0) & (s[:, 3:].detach() > 0)  # kornia returns zeros outside the image
        return _truncated_l1(s[:, :3], tgt_img, valid)

    for _ in range(ITERS):
        T = pose_exp(xi)
        loss = direction(src_p, img_c, dep_c, T) + direction(src_c, img_p, dep_p, pose_inverse(T))
        opt.zero_grad()
        loss.sum().backward()
        opt.step()
    return xi.detach()


# ----------------------------------------------------------------------------- methods


def methods(sc: dict, B: int = 1) -> dict[str, Callable[[], object]]:
    """The timed calls on scene ``sc`` with ``B`` hypotheses (one call = one frame's correction)."""
    (i0, i1, i2), (d0, d1, d2), K = sc["images"], sc["depths"], sc["K"]
    T21 = sc["T21_init"].expand(B, 4, 4)
    T10 = sc["T10"].expand(B, 4, 4)
    fused, autograd = DOCConfig(backend="fused"), DOCConfig(backend="autograd")
    return {
        "DOC docvo fused": lambda: refine_pair(i1, i2, d1, d2, K, T21, fused),
        "DOC docvo autograd": lambda: refine_pair(i1, i2, d1, d2, K, T21, autograd),
        "DOC reference (Monodepth2 layers)": lambda: reference_pair(i1, i2, d1, d2, K, T21),
        "DOC kornia": lambda: kornia_pair(i1, i2, d1, d2, K, T21),
        "DOC+ docvo fused": lambda: refine_triplet(i0, i1, i2, d0, d1, d2, K, T10, T21, fused),
        "DOC+ docvo autograd": lambda: refine_triplet(i0, i1, i2, d0, d1, d2, K, T10, T21, autograd),
    }


#: Methods that minimise exactly the energy of ``docvo fused`` (the same value and gradient to
#: round-off), and the fused method each is checked against.  The references are left out: they
#: differ in details (kornia has no occlusion mask; the Monodepth2-style one has no border
#: tolerance), so their poses end about 1e-3 away.
SAME_ENERGY = {
    "DOC docvo autograd": "DOC docvo fused",
    "DOC+ docvo autograd": "DOC+ docvo fused",
}


def refined_pose(result: object) -> torch.Tensor:
    """The refined current pose vector ``(B, 6)`` of any method's result."""
    if isinstance(result, torch.Tensor):
        return result
    return result.xi_cur if hasattr(result, "xi_cur") else result.xi  # type: ignore[attr-defined]


def disagreement(calls: dict[str, Callable[[], object]]) -> dict[str, float]:
    """``max |xi - xi_fused|`` (radians and metres) of each method of :data:`SAME_ENERGY` against its
    fused counterpart, one call each: the timed methods must solve the same problem."""
    poses = {k: refined_pose(calls[k]()) for k in {*SAME_ENERGY, *SAME_ENERGY.values()}}
    return {k: float((poses[k].double() - poses[ref].double()).abs().max()) for k, ref in SAME_ENERGY.items()}


def time_interleaved(calls: dict[str, Callable[[], object]], reps: int) -> dict[str, float]:
    """Median seconds per call, repetitions interleaved across methods (load drifts hit all alike)."""
    for f in calls.values():
        f()  # warm-up: kernel compilation / cache load, allocator
    times: dict[str, list[float]] = {k: [] for k in calls}
    for _ in range(reps):
        for k, f in calls.items():
            t = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t)
    return {k: statistics.median(v) for k, v in times.items()}


def time_alone(calls: dict[str, Callable[[], object]], reps: int, settle_s: float = 1.0) -> dict[str, float]:
    """Median seconds per call, each method's repetitions back to back after ``settle_s`` of sleep,
    so that no method runs right after another library's calls (torch's OpenMP workers keep
    spinning for a while after each call and slow the next method's threads)."""
    out = {}
    for k, f in calls.items():
        f()
        time.sleep(settle_s)
        v = []
        for _ in range(reps):
            t = time.perf_counter()
            f()
            v.append(time.perf_counter() - t)
        out[k] = statistics.median(v)
    return out


#: The optimiser rows of the ``optimizers`` section: label -> ``DOCConfig.optimizer``.
OPTIMIZERS = {"Adam": "adam", "Gauss-Newton": "gauss-newton", "Levenberg-Marquardt": "levenberg-marquardt"}


def optimizer_calls(sc: dict, iterations: int) -> dict[tuple[str, int], Callable[[], object]]:
    """``(optimiser label, pyramid levels) -> call`` of ``refine_pair`` (fused backend) on scene
    ``sc`` with ``iterations`` per level, for 1 and 3 levels."""
    (_, i1, i2), (_, d1, d2), K = sc["images"], sc["depths"], sc["K"]
    T21 = sc["T21_init"]
    calls = {}
    for label, optimizer in OPTIMIZERS.items():
        for levels in (1, 3):
            cfg = DOCConfig(backend="fused", optimizer=optimizer, pyramid_levels=levels, iterations=iterations)
            calls[(label, levels)] = lambda cfg=cfg: refine_pair(i1, i2, d1, d2, K, T21, cfg)
    return calls


def optimizers_section(sizes: list[tuple[int, int]], threads: list[int], reps: int) -> list[dict]:
    """Per-iteration and per-call cost of Adam, Gauss-Newton and LM with 1 and 3 pyramid levels,
    at each size and thread count: set-up = a call with 0 iterations, per iteration = (call(20) -
    call(0)) / 20 (one iteration at every level), both medians of interleaved repetitions."""
    from docvo.threads import threads_limited

    rows = []
    for n in threads:
        with threads_limited(n):
            for H, W in sizes:
                sc = scene("two-planes", H, W)
                zero, full = optimizer_calls(sc, 0), optimizer_calls(sc, ITERS)
                t = time_interleaved({**{("0", *k): f for k, f in zero.items()}, **{("N", *k): f for k, f in full.items()}}, reps)
                for (label, levels) in zero:
                    t0, tn = t[("0", label, levels)], t[("N", label, levels)]
                    rows.append({"threads": n, "size": f"{W}x{H}", "optimizer": label, "levels": levels,
                                 "setup_ms": 1e3 * t0, "per_iteration_ms": 1e3 * (tn - t0) / ITERS, "call_ms": 1e3 * tn})
    return rows


def level_costs(sc: dict, optimizer: str, levels: int, reps: int) -> list[dict]:
    """What each level of a ``levels``-level ``refine_pair`` call costs (fused backend, DOC): its
    pixels, its set-up (frames, packing, objective: ``make_level``), a ``minimise`` of 0 iterations
    (the start's energy and the best-iterate bookkeeping) and one iteration (``(minimise(20) -
    minimise(0)) / 20``), medians of ``reps`` interleaved repetitions; level 0 is the finest."""
    from docvo.correction.coarse_to_fine import Level, minimise
    from docvo.correction.gauss_newton import linearisation
    from docvo.correction.objective import make_objective
    from docvo.correction.problem import pair_problem
    from docvo.correction.pyramid import build_pyramid
    from docvo.correction.refine import _frames

    (_, i1, i2), (_, d1, d2), K = sc["images"], sc["depths"], sc["K"]
    cfg = DOCConfig(backend="fused", optimizer=optimizer, pyramid_levels=levels, iterations=ITERS)
    problem = pair_problem()
    x0 = pose_log(sc["T21_init"])
    pyramid = build_pyramid((i1, i2), (d1, d2), (None, None), K.expand(1, 3, 3).to(i1.dtype), levels)

    def make_level(level: int) -> Level:
        lv = pyramid[level]
        frames = _frames(lv.images, lv.depths, lv.explains, lv.K, 1)
        objective = make_objective(problem, frames, lv.K, cfg)
        return Level(objective, linearisation(problem, frames, lv.K, cfg, objective))

    built = {lv: make_level(lv) for lv in range(levels)}
    calls = {}
    for lv in range(levels):
        calls[("set-up", lv)] = lambda lv=lv: make_level(lv)
        for n in (0, ITERS):
            calls[(n, lv)] = lambda lv=lv, n=n: minimise(built[lv], x0, n, problem, cfg)
    t = time_interleaved(calls, reps)
    rows = []
    for lv in range(levels):
        H, W = pyramid[lv].images[0].shape[-2:]
        rows.append({"level": lv, "pixels": H * W, "setup_ms": 1e3 * t[("set-up", lv)], "start_ms": 1e3 * t[(0, lv)],
                     "per_iteration_ms": 1e3 * (t[(ITERS, lv)] - t[(0, lv)]) / ITERS})
    return rows


def print_level_costs(label: str, rows: list[dict]) -> None:
    """One table of :func:`level_costs`, each level's share of the finest level's pixels and time."""
    fine = rows[0]
    print(f"{label}:")
    print(f"  {'level':>5} {'pixels':>7} {'x pixels':>8} {'set-up ms':>9} {'0-it ms':>8} {'ms/iter':>8} {'x ms/iter':>9}")
    for r in rows:
        print(f"  {r['level']:5d} {r['pixels']:7d} {r['pixels'] / fine['pixels']:8.3f} {r['setup_ms']:9.2f} {r['start_ms']:8.2f} "
              f"{r['per_iteration_ms']:8.2f} {r['per_iteration_ms'] / fine['per_iteration_ms']:9.3f}")


#: Where a Gauss-Newton call spends its time: label -> the functions whose cumulative time is that
#: stage's (cProfile; a Python function by its name, a built-in by a part of its name; the stages
#: do not overlap).
GN_STAGES = {
    "normal equations: truncation statistics + fused pass": ("fused_normal_equations",),
    "pose-chain Jacobian (closed form)": ("chain_left_jacobians",),
    "energy of each candidate (fused)": ("value",),
    "damped solve": ("linalg_solve",),
}


def gauss_newton_split(sc: dict, levels: int = 1) -> tuple[float, dict[str, float]]:
    """One Gauss-Newton call (20 iterations) under cProfile: its time and the share of each stage of
    :data:`GN_STAGES` (profiling slows small calls, so read the shares, not the times)."""
    import cProfile
    import pstats

    call = optimizer_calls(sc, ITERS)[("Gauss-Newton", levels)]
    call()
    prof = cProfile.Profile()
    prof.enable()
    call()
    prof.disable()
    stats = pstats.Stats(prof).stats  # (file, line, name) -> (cc, nc, tt, ct, callers)
    total = sum(tt for (_, _, _), (_, _, tt, _, _) in stats.items())
    shares = {}
    for label, names in GN_STAGES.items():
        shares[label] = sum(ct for (_, _, name), (_, _, _, ct, _) in stats.items()
                            if name in names or (name.startswith("<") and any(n in name for n in names))) / total
    return total, shares


def print_optimizers(rows: list[dict]) -> None:
    """The section's table: each row's ratio per iteration to Adam with the same levels, and for 3
    levels the ratio of a call to the 1-level call of the same optimiser."""
    key = {(r["threads"], r["size"], r["optimizer"], r["levels"]): r for r in rows}
    print(f"{'threads':>7} {'size':>8} {'optimiser':22s} {'levels':>6} {'set-up ms':>10} {'ms/iter':>8} {'ms/call':>8} "
          f"{'iter x Adam':>11} {'call x 1 level':>14}")
    for r in rows:
        adam = key[(r["threads"], r["size"], "Adam", r["levels"])]
        one = key[(r["threads"], r["size"], r["optimizer"], 1)]
        vs_one = f"{r['call_ms'] / one['call_ms']:14.2f}" if r["levels"] > 1 else f"{'':14s}"
        print(f"{r['threads']:7d} {r['size']:>8} {r['optimizer']:22s} {r['levels']:6d} {r['setup_ms']:10.2f} "
              f"{r['per_iteration_ms']:8.2f} {r['call_ms']:8.2f} {r['per_iteration_ms'] / adam['per_iteration_ms']:11.2f} {vs_one}")


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _sampled_peak(f: Callable[[], object]) -> int:
    """Peak resident bytes during ``f()`` over the resident bytes before it (``/proc/self/statm``
    read every millisecond by a thread)."""
    import threading

    base = _rss_bytes()
    peak = [base]
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            peak[0] = max(peak[0], _rss_bytes())
            time.sleep(0.001)

    th = threading.Thread(target=sample)
    th.start()
    try:
        f()
    finally:
        done.set()
        th.join()
    return max(peak[0], _rss_bytes()) - base


def memory_child(method: str, scene_file: str) -> None:
    """In a fresh process: warm ``method`` up at 104x32, load the inputs saved in ``scene_file`` (so
    that rendering them raised no high-water mark here), then measure one call; prints one JSON
    line ``{"sampled_mib", "tracemalloc_mib"}``.  (``ru_maxrss`` is no use here: the imports leave a
    higher high-water mark than any of the calls.)"""
    import json
    import tracemalloc

    methods(scene("two-planes", 32, 104))[method]()  # compile kernels, load libraries
    call = methods(torch.load(scene_file))[method]
    gc.collect()
    tracemalloc.start()
    sampled = _sampled_peak(call)
    _, traced = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(json.dumps({"sampled_mib": sampled / 2**20, "tracemalloc_mib": traced / 2**20}))


def peak_memory(method: str, sc: dict) -> dict[str, float]:
    """Peak memory of one call of ``method`` on scene ``sc`` (see :func:`memory_child`), in a fresh
    subprocess so that no other method's allocations or cached pools count."""
    import json
    import subprocess
    import sys
    import tempfile

    # Every allocation of 64 KiB or more gets its own mapping, returned to the system when freed, so
    # that the resident set follows live memory instead of staying at glibc's heap high-water mark
    # (torch's CPU allocator and numpy both allocate through malloc).
    env = dict(os.environ, MALLOC_MMAP_THRESHOLD_="65536", MALLOC_TRIM_THRESHOLD_="0")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "scene.pt")
        torch.save(sc, path)
        out = subprocess.run(
            [sys.executable, os.path.abspath(__file__), "--memory-child", method, path],
            capture_output=True, text=True, check=True, env=env,
        ).stdout
    return json.loads(out.strip().splitlines()[-1])


# ----------------------------------------------------------------------------- pipeline


def pipeline_per_frame(H: int, W: int, n_frames: int, reps: int) -> dict[str, float]:
    """Seconds per frame of :func:`docvo.vo.pipeline.run_sequence` (none / DOC / DOC+) on an analytic
    corridor at ``W x H``, without networks (ground-truth depth and explainability, noisy
    ground-truth initial poses) and with Depth-CNN + Pose-CNN inference (default-size networks,
    random weights, built for ``W x H``); median over ``reps`` runs after a warm-up run."""
    from docvo.vo.depth_sources import GroundTruthDepth, NetworkDepth
    from docvo.networks.config import DepthNetConfig, PoseNetConfig
    from docvo.networks.depth_net import DepthNet
    from docvo.networks.pose_net import PoseNet
    from docvo.vo.pipeline import run_sequence
    from docvo.vo.pose_sources import NetworkPoses, NoisyGroundTruthPoses
    from docvo.vo.settings import PoseNoise

    seq = corridor_sequence(n_frames=n_frames, size=(W, H), seed=0)
    torch.manual_seed(0)
    depth_net = DepthNet(DepthNetConfig(height=H, width_px=W)).eval()
    pose_net = PoseNet(PoseNetConfig(height=H, width_px=W)).eval()
    sources = {
        "no network": (GroundTruthDepth(seq), NoisyGroundTruthPoses(seq.poses, PoseNoise(), 0)),
        "Depth-CNN + Pose-CNN": (NetworkDepth(depth_net.predict), NetworkPoses(pose_net.predict)),
    }
    calls: dict[str, Callable[[], object]] = {}
    for src_name, (depth, init) in sources.items():
        for method in ("none", "doc", "doc+"):
            def run(method=method, depth=depth, init=init) -> object:
                with torch.inference_mode(False):
                    return run_sequence(seq, method, depth, init, DOCConfig(backend="fused"), progress=False)
            calls[f"{method:5s} {src_name}"] = run
    t = time_interleaved(calls, reps)
    return {k: v / (n_frames - 1) for k, v in t.items()}


def llvm_target() -> str:
    """The CPU as LLVM names it (``skylake-avx512``, ``rocketlake``), or ``unknown CPU``."""
    try:
        import llvmlite.binding as llvm

        return f"LLVM target {llvm.get_host_cpu_name()}"
    except ImportError:
        return "unknown CPU"


def machine() -> str:
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    # The fused kernels' speed hangs on the vector width LLVM targets (512-bit on AVX-512).
    cpu += f" ({llvm_target()})"
    try:
        import numba

        nb = f"numba {numba.__version__} ({numba.get_num_threads()} threads, {numba.threading_layer() if numba.get_num_threads() else '-'} layer)"
    except (ImportError, ValueError):
        nb = "numba not installed or no parallel layer loaded yet"
    return (f"docvo from {os.path.dirname(docvo.__file__)} | {platform.platform()} | {cpu} | {os.cpu_count()} logical CPUs | torch {torch.__version__} "
            f"({torch.get_num_threads()} threads) | {nb} | Python {platform.python_version()} | "
            f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', '(unset)')}")


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=5, help="timed repetitions per method (median reported)")
    ap.add_argument("--quick", action="store_true", help="one repetition, small sizes only")
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory subprocesses")
    ap.add_argument("--no-pipeline", action="store_true", help="skip the whole-pipeline section")
    ap.add_argument("--sections", default="single,batched,pipeline",
                    help="comma-separated: single, batched, pipeline, optimizers (Adam / Gauss-Newton / LM with 1 and 3 "
                         "pyramid levels, 416x128 and 832x256, 1 and 2 threads: ms per iteration, per call, ratio to Adam)")
    ap.add_argument("--scenes", default="two-planes,corridor")
    ap.add_argument("--alone", action="store_true",
                    help="single section: time each method's repetitions back to back instead of interleaved")
    ap.add_argument("--figure", help="write a bar chart of the first scene's 832x256 times here (e.g. docs/figures/speed.png)")
    ap.add_argument("--tolerance", type=float, default=1e-4,
                    help="single section: exit with status 1 when a method of the same energy ends more than this "
                         "(max |xi| difference, rad and m) from docvo fused")
    ap.add_argument("--memory-child", nargs=2, metavar=("METHOD", "SCENE_FILE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        memory_child(*args.memory_child)
        return
    sections = set(args.sections.split(","))
    if args.no_pipeline:
        sections.discard("pipeline")
    reps = 1 if args.quick else args.reps
    sizes = [(128, 416)] if args.quick else [(256, 832), (128, 416)]
    print(f"machine: {machine()}")
    print(f"load average at start (1, 5, 15 min): {load()}")
    print(f"{ITERS} Adam iterations per call, float32, truncated L1 + compensated occlusion; median of {reps}")

    first: dict[str, float] = {}
    worst = 0.0
    if "single" in sections:
        for scene_name in args.scenes.split(","):
            for H, W in sizes:
                sc = scene(scene_name, H, W)
                calls = methods(sc)
                t = time_alone(calls, reps) if args.alone else time_interleaved(calls, reps)
                if not first:
                    # The host goes in the title: the same code runs several times slower on another CPU.
                    first = dict(t, title=f"{scene_name} {W}x{H}, {ITERS} iterations, {llvm_target()}, "
                                          f"load {load().split()[0]}")  # type: ignore[arg-type]
                how = "each method alone" if args.alone else "interleaved"
                print(f"\n== {scene_name} {W}x{H}, B = 1, {how} (load before/after: {load()}) ==")
                print(f"{'method':36s} {'ms/iter':>9s} {'FPS':>7s} {'x fused':>8s} {'peak RSS MiB':>13s} {'numpy MiB':>10s}")
                for k, v in t.items():
                    base = t["DOC+ docvo fused"] if k.startswith("DOC+") else t["DOC docvo fused"]
                    mem = ""
                    if not args.no_memory:
                        m = peak_memory(k, sc)
                        mem = f"{m['sampled_mib']:13.1f} {m['tracemalloc_mib']:10.1f}"
                    print(f"{k:36s} {v / ITERS * 1e3:9.2f} {1 / v:7.2f} {v / base:8.2f} {mem}")
                gaps = disagreement(calls)
                worst = max(worst, *gaps.values())
                print("max |xi - xi_fused|: " + ", ".join(f"{k} {v:.3e}" for k, v in gaps.items()))

    if "batched" in sections:
        # Batched trials: B hypotheses for one image pair (the convergence studies' workload).
        H, W = 64, 208
        B = 16 if args.quick else 64
        sc = scene("two-planes", H, W)
        batched = methods(sc, B)
        single = methods(sc, 1)
        n_single = 4 if args.quick else 8
        calls = {
            "docvo fused, batched": batched["DOC docvo fused"],
            "docvo autograd, batched": batched["DOC docvo autograd"],
            "reference, batched": batched["DOC reference (Monodepth2 layers)"],
            "docvo fused, one at a time": lambda: [single["DOC docvo fused"]() for _ in range(n_single)],
            "reference, one at a time": lambda: [single["DOC reference (Monodepth2 layers)"]() for _ in range(n_single)],
        }
        t = time_interleaved(calls, reps)
        rate = {k: (n_single if "one at a time" in k else B) * ITERS / v for k, v in t.items()}
        print(f"\n== batched trials, two-planes {W}x{H}: B = {B} hypotheses of one pair vs {n_single} problems one at a time (load: {load()}) ==")
        print(f"{'method':36s} {'trial-it/s':>11s} {'x reference batched':>20s}")
        for k, r in rate.items():
            print(f"{k:36s} {r:11.0f} {r / rate['reference, batched']:20.2f}")

    if "pipeline" in sections:
        H, W = (128, 416) if args.quick else (256, 832)
        n_frames = 4 if args.quick else 8
        t = pipeline_per_frame(H, W, n_frames, reps)
        print(f"\n== whole pipeline (run_sequence), corridor {W}x{H}, {n_frames} frames, per frame (load: {load()}) ==")
        print(f"{'method and sources':36s} {'ms/frame':>9s} {'FPS':>7s}")
        for k, v in t.items():
            print(f"{k:36s} {v * 1e3:9.1f} {1 / v:7.2f}")
    if "optimizers" in sections:
        threads = [1] if args.quick else [1, 2]
        print(f"\n== optimisers, two-planes, fused backend, {ITERS} iterations per level, 1 and 3 levels "
              f"(load before: {load()}) ==")
        print_optimizers(optimizers_section(sizes[::-1], threads, reps))
        H, W = sizes[0]
        total, shares = gauss_newton_split(scene("two-planes", H, W))
        print(f"\nwhere a Gauss-Newton call goes, {W}x{H}, 1 level, {ITERS} iterations (cProfile, {1e3 * total:.0f} ms profiled):")
        for label, share in shares.items():
            print(f"  {label:48s} {100 * share:5.1f} %")
        print(f"  {'the rest (Python, torch glue, set-up)':48s} {100 * (1 - sum(shares.values())):5.1f} %")
        from docvo.threads import threads_limited

        print(f"\nwhat each level of a 3-level call costs, 1 thread (level 0 = finest; x = share of level 0; load: {load()}):")
        with threads_limited(1):
            for H, W in sizes[::-1]:
                sc = scene("two-planes", H, W)
                for label in ("Adam", "Gauss-Newton"):
                    print_level_costs(f"{label}, {W}x{H}", level_costs(sc, OPTIMIZERS[label], 3, reps))
        print(f"(load after: {load()})")
    print(f"\nload average at end (1, 5, 15 min): {load()}")
    if not worst <= args.tolerance:  # NaN fails too
        sys.exit(f"methods of the same energy disagree: max |xi - xi_fused| = {worst:.3e} > --tolerance {args.tolerance:g}")
    if args.figure and first:
        speed_figure(first, args.figure)


def speed_figure(t: dict, path: str) -> None:
    """Horizontal bars: milliseconds per iteration of each method (one ``time_interleaved`` result),
    coloured by method family as in every docvo figure (DOC blue, DOC+ red); docvo's fused kernels
    solid, the other implementations of the same energy hatched."""
    from matplotlib.patches import Patch

    from docvo.viz.figures import new_figure, save_figure
    from docvo.viz.style import FAMILY_COLOURS, family, legend_outside

    title = t.pop("title")
    names = list(t)[::-1]
    ms = [t[k] / ITERS * 1e3 for k in names]
    colours = [FAMILY_COLOURS.get(family(k) or "", "#7f7f7f") for k in names]
    fig = new_figure(figsize=(8, 3.2), layout="constrained")
    ax = fig.subplots()
    bars = ax.barh(names, ms, color=[c if "fused" in k else "white" for k, c in zip(names, colours)],
                   edgecolor=colours, hatch=["" if "fused" in k else "///" for k in names], linewidth=1.2)
    ax.bar_label(bars, labels=[f"{m:.1f} ms ({1e3 / (m * ITERS):.1f} calls/s)" for m in ms], padding=3, fontsize=8)
    ax.set_xlabel(f"milliseconds per iteration (whole call / {ITERS})")
    ax.set_xlim(0, max(ms) * 1.5)
    ax.set_title(title, fontsize=9)
    legend_outside(ax, handles=[Patch(facecolor="#555555", edgecolor="#555555", label="docvo fused kernel"),
                                Patch(facecolor="white", edgecolor="#555555", hatch="///", label="autograd / reference")])
    save_figure(fig, path)


if __name__ == "__main__":
    main()
