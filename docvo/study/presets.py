"""Named studies (``docvo study --preset NAME``), each finishing in minutes at its default size.

* ``basin``: frequency of convergence against rotation, translation and combined perturbation size
  for DOC (paper's single rate), DOC with a separate translation rate, DOC with more iterations,
  and DOC+; plus where the energy's own minimum lies.
* ``lr``: the same table over a log grid of Adam rates; recommends the rate with the widest basin
  among those whose final error is within ``LR_MARGIN`` of the best.
* ``masks``: street with moving cars: no mask, each occlusion form, explainability (ground truth),
  both; and precision/recall of the masks against the renderer's exact occlusion and exact
  unexplainable (dynamic or non-Lambertian) pixels.
* ``ablation``: the paper's Table III rows (a)-(h) as whole sequence runs (RTE, RRE, ATE).
* ``sweeps``: the loss (truncated L1, L1, SSIM), the depth source (exact; log-normal noise of
  sigma 0.05 and 0.1; a +5 % scale bias), photometric nuisances (exposure change, sensor noise,
  moving cars) and the scene (``street``, ``room``) on one shared table.
* ``optimizers``: Adam (the paper; also with 60 iterations), Gauss-Newton and Levenberg-Marquardt
  (truncation and Huber IRLS weights), and each optimiser on a 3-level pyramid, on the basin
  table; the summary's ``seconds`` give the wall time of each, and ``error_vs_time.png`` the mean
  error against wall time.
* ``optimizers-sequence``: DOC and DOC+ over whole rendered ``street`` and ``room`` sequences
  (RTE, RRE, ATE) per optimiser (Adam, Gauss-Newton, Levenberg-Marquardt), each on one level and
  on a coarse-to-fine pyramid, from seeded noisy initial poses at the demo's noise and at three
  times its random part; ``optimizers_sequence.{json,csv,png}``.

Scenes are rendered into memory with ``sim`` (this layer joins ``docvo`` and ``sim``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
from tqdm.auto import tqdm

from docvo.data.atomic import prepare_output_dir, write_json_atomic
from docvo.correction.refine import DOCConfig
from docvo.correction.energy import EnergyTerms, prepare_frame, warp_term
from docvo.study.perturbations import PerturbationTable, make_table
from docvo.study.problems import PairProblem, pair_from_sequence, triplet_from_sequence
from docvo.study.report import plot_error_per_iteration, write_study
from docvo.study.success import SuccessCriterion
from docvo.study.trials import TrialRecord, energy_minimum, run_trials

#: Final-error margin of the learning-rate choice: a rate qualifies when its median final rotation
#: error over converged-size perturbations is at most (1 + LR_MARGIN) times the best rate's.
LR_MARGIN = 0.5
LR_GRID = (1e-4, 3e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2)
ROTATION_DEG = (0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0)
TRANSLATION_M = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
COMBINED = ((0.5, 0.05), (1.0, 0.1), (2.0, 0.2))


@dataclass(frozen=True)
class StudyScene:
    """The rendered sequence a study draws its problems from."""

    scene: str = "street"
    frames: int = 8
    size: tuple[int, int] = (208, 64)
    seed: int = 0
    scene_params: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    pair_frames: tuple[int, ...] = (2, 5)


@dataclass(frozen=True)
class PresetSettings:
    """Size of a preset run (defaults keep every preset to minutes on two cores).

    ``sequence_frames`` is the length of the ablation's whole-sequence runs; the other presets use
    ``scene.frames`` frames and the pairs ``scene.pair_frames``.
    """

    scene: StudyScene = field(default_factory=StudyScene)
    trials: int = 8
    seed: int = 0
    criterion: SuccessCriterion = field(default_factory=SuccessCriterion)
    sequence_frames: int = 40
    progress: bool = True


def render_study_sequence(s: StudyScene) -> Any:
    from sim.sequence import generate_sequence

    return generate_sequence(s.scene, s.frames, s.size, seed=s.seed, scene_params=s.scene_params or None, progress=False, **s.options)


def _run_configs(
    problems: list, table: PerturbationTable, configs: dict[str, tuple[str, DOCConfig]], progress: bool, triplets: list | None = None
) -> list[TrialRecord]:
    records = []
    jobs = [(label, method, cfg, i) for label, (method, cfg) in configs.items() for i in range(len(problems))]
    for label, method, cfg, i in tqdm(jobs, desc="trials", unit="config", disable=not progress):
        problem = triplets[i] if method == "doc+" else problems[i]
        records.append(run_trials(problem, table, cfg, label=label))
    return records


def _minima(problems: list[PairProblem], config: DOCConfig) -> list[dict[str, float]]:
    out = []
    for p in problems:
        r, t = energy_minimum(p, config)
        out.append({"problem": p.name, "rot_deg": r, "trans_m": t})
    return out


def preset_basin(out: Path, s: PresetSettings) -> dict[str, Any]:
    seq = render_study_sequence(s.scene)
    pairs = [pair_from_sequence(seq, i) for i in s.scene.pair_frames]
    triplets = [triplet_from_sequence(seq, i) for i in s.scene.pair_frames]
    table = make_table(ROTATION_DEG, TRANSLATION_M, COMBINED, trials=s.trials, seed=s.seed)
    base = DOCConfig()
    configs = {
        f"DOC lr={base.lr:g}": ("doc", base),
        f"DOC lr={base.lr:g}, lr_t={4 * base.lr:g}": ("doc", replace(base, lr_translation=4 * base.lr)),
        f"DOC lr={base.lr:g}, 60 it": ("doc", replace(base, iterations=60)),
        f"DOC+ lr={base.lr:g}": ("doc+", base),
    }
    records = _run_configs(pairs, table, configs, s.progress, triplets)
    extra = {"preset": "basin", "settings": _settings_dict(s), "energy_minimum": _minima(pairs, base)}
    return write_study(out, records, s.criterion, extra)


def choose_learning_rate(summary: dict[str, Any], lrs: dict[str, float]) -> dict[str, Any]:
    """Widest basin (highest overall success rate) among rates whose median final rotation error
    is within ``LR_MARGIN`` of the best rate's."""
    med = {label: summary[label]["median_final_rot_deg"] for label in lrs}
    best_err = min(med.values())
    eligible = [label for label in lrs if med[label] <= (1 + LR_MARGIN) * best_err]
    chosen = max(eligible, key=lambda label: (summary[label]["success_rate"], -med[label]))
    return {
        "chosen_lr": lrs[chosen],
        "rule": f"highest success rate among rates with median final rotation error <= {1 + LR_MARGIN:g} x best ({best_err:.4g} deg)",
        "per_rate": {str(lrs[l]): {"success_rate": summary[l]["success_rate"], "median_final_rot_deg": med[l], "median_final_trans_m": summary[l]["median_final_trans_m"]} for l in lrs},
    }


def preset_lr(out: Path, s: PresetSettings) -> dict[str, Any]:
    seq = render_study_sequence(s.scene)
    pairs = [pair_from_sequence(seq, i) for i in s.scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=s.seed)
    lrs = {f"lr={lr:g}": lr for lr in LR_GRID}
    configs = {label: ("doc", DOCConfig(lr=lr)) for label, lr in lrs.items()}
    records = _run_configs(pairs, table, configs, s.progress)
    from docvo.study.report import summarise

    choice = choose_learning_rate(summarise(records, s.criterion), lrs)
    doc = write_study(out, records, s.criterion, {"preset": "lr", "settings": _settings_dict(s), "learning_rate": choice})
    _plot_lr_curve(out / "learning_rate.png", choice)
    return doc


def _plot_lr_curve(path: Path, choice: dict[str, Any]) -> None:
    from docvo.viz.figures import new_figure, save_figure

    lrs = [float(k) for k in choice["per_rate"]]
    rates = [v["success_rate"] for v in choice["per_rate"].values()]
    errs = [v["median_final_rot_deg"] for v in choice["per_rate"].values()]
    fig = new_figure(figsize=(5.5, 3.4))
    a = fig.subplots()
    a.plot(lrs, rates, "o-", color="C0")
    a.set(xscale="log", xlabel="Adam learning rate", ylabel="frequency of convergence", ylim=(-0.03, 1.03))
    b = a.twinx()
    b.plot(lrs, errs, "s--", color="C1")
    b.set(yscale="log", ylabel="median final rotation error (deg)")
    a.axvline(choice["chosen_lr"], color="k", lw=0.8, ls=":")
    a.set_title(f"chosen lr = {choice['chosen_lr']:g}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def _pr(flagged: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    tp = float((flagged & truth).sum())
    return {
        "precision": tp / max(float(flagged.sum()), 1.0),
        "recall": tp / max(float(truth.sum()), 1.0),
        "flagged": int(flagged.sum()),
        "truth": int(truth.sum()),
    }


def mask_quality(seq: Any, i: int) -> dict[str, Any]:
    """Precision/recall, at the true pose, of each occlusion form against the renderer's occlusion
    of frame ``i`` in frame ``i-1``, and of the truncation ``M_std`` against the exact unexplainable
    (dynamic or non-Lambertian) pixels, over the forward warp's valid pixels."""
    p = pair_from_sequence(seq, i, explain="gt")
    K = p.K[None]
    prev = prepare_frame(p.image_prev, p.depth_prev, K)
    cur = prepare_frame(p.image_cur, p.depth_cur, K)
    T = p.T_gt[None]
    occ_true = np.asarray(seq.occlusion(i), bool)
    unexplainable = ~np.asarray(seq.explainable_mask(i), bool) & (np.asarray(seq.depth(i)) > 0)
    out: dict[str, Any] = {"frame": i}
    # d_m = 5 m (paper) keeps every farther pixel, so most of a street is never masked; the
    # unbounded variant measures the depth test itself.
    for form in ("printed", "compensated"):
        for d_max, tag in ((DOCConfig().d_max, "paper_dm"), (float("inf"), "no_dm")):
            w = warp_term(prev, cur, T, K, EnergyTerms(loss="l1", occlusion=True, occlusion_form=form, d_max=d_max))
            valid = w.valid[0, 0].numpy()
            out[f"occlusion_{form}_{tag}"] = _pr(~w.occlusion[0, 0].numpy() & valid, occ_true & valid)
    w = warp_term(prev, cur, T, K, EnergyTerms(loss="l1_truncated", occlusion=False))
    valid = w.valid[0, 0].numpy()
    out["truncation_vs_unexplainable"] = _pr(valid & (w.weight[0, 0].numpy() == 0), unexplainable & valid)
    out["truncation_vs_occluded_or_unexplainable"] = _pr(valid & (w.weight[0, 0].numpy() == 0), (unexplainable | occ_true) & valid)
    return out


def preset_masks(out: Path, s: PresetSettings) -> dict[str, Any]:
    scene = s.scene if s.scene.scene_params else replace(s.scene, scene_params={"n_moving_cars": 4})
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i, explain="gt") for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=s.seed)
    base = DOCConfig()
    configs = {
        "no mask": ("doc", replace(base, occlusion_mask=False, explainability_mask=False)),
        "occlusion (printed)": ("doc", replace(base, occlusion_form="printed", explainability_mask=False)),
        "occlusion (compensated)": ("doc", replace(base, explainability_mask=False)),
        "occlusion (compensated, no d_m)": ("doc", replace(base, explainability_mask=False, d_max=float("inf"))),
        "explainability (gt)": ("doc", replace(base, occlusion_mask=False)),
        "both": ("doc", base),
        "both (no d_m)": ("doc", replace(base, d_max=float("inf"))),
    }
    records = _run_configs(pairs, table, configs, s.progress)
    quality = [mask_quality(seq, i) for i in scene.pair_frames]
    return write_study(out, records, s.criterion, {"preset": "masks", "settings": _settings_dict(s), "scene_params": scene.scene_params, "mask_quality": quality})


ABLATION_ROWS: dict[str, tuple[str, dict[str, Any]]] = {
    "(a) DOC w/o mask": ("doc", dict(occlusion_mask=False, explainability_mask=False)),
    "(b) w/ explainability mask": ("doc", dict(occlusion_mask=False)),
    "(c) w/ occlusion mask": ("doc", dict(explainability_mask=False)),
    "(d) DOC w/o truncation": ("doc", dict(loss="l1")),
    "(e) DOC w/ SSIM": ("doc", dict(loss="ssim")),
    "(f) DOC": ("doc", dict()),
    "(g) DOC+ w/ SSIM": ("doc+", dict(loss="ssim")),
    "(h) DOC+": ("doc+", dict()),
}


def preset_ablation(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Table III on a rendered street with moving cars: each row a whole-sequence run from the same
    noisy initial poses, ground-truth depth and ground-truth explainability."""
    from docvo.vo.depth_sources import GroundTruthDepth
    from docvo.metrics.trajectory import evaluate
    from docvo.vo.pipeline import run_sequence
    from docvo.vo.pose_sources import NoisyGroundTruthPoses
    from docvo.metrics.trajectory import default_segment_lengths

    scene = replace(s.scene, frames=s.sequence_frames, scene_params=s.scene.scene_params or {"n_moving_cars": 4})
    seq = render_study_sequence(scene)
    gt = np.asarray(seq.poses, dtype=np.float64)
    lengths = default_segment_lengths(gt)
    init = NoisyGroundTruthPoses(gt, seed=s.seed)
    depth = GroundTruthDepth(seq)
    rows = {}
    baseline = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3")
    rows["initial poses"] = baseline.to_dict()
    for label, (method, fields) in tqdm(ABLATION_ROWS.items(), desc="ablation", disable=not s.progress):
        run = run_sequence(seq, method, depth, init, replace(DOCConfig(), **fields), progress=False)
        rows[label] = evaluate(gt, run.poses, lengths, "se3").to_dict()
    doc = {"preset": "ablation", "settings": _settings_dict(s), "scene": asdict(scene), "segment_lengths": list(lengths), "rows": rows}
    prepare_output_dir(out)
    write_json_atomic(out / "ablation.json", doc)
    return doc


#: The ``sweeps`` preset's variations: label -> (scene changes, depth noise (sigma, scale bias) or
#: None for exact depth, DOCConfig changes).  Every row uses the same perturbation table.
SWEEP_ROWS: dict[str, tuple[dict[str, Any], tuple[float, float] | None, dict[str, Any]]] = {
    "truncated L1 (default)": ({}, None, {}),
    "loss: L1": ({}, None, {"loss": "l1"}),
    "loss: SSIM + L1": ({}, None, {"loss": "ssim"}),
    "depth: noise sigma 0.05": ({}, (0.05, 0.0), {}),
    "depth: noise sigma 0.10": ({}, (0.10, 0.0), {}),
    "depth: scale +5%": ({}, (0.0, 0.05), {}),
    "exposure change (log-gain std 0.1)": ({"options": {"exposure_std": 0.1}}, None, {}),
    "sensor noise (std 0.02)": ({"options": {"noise_std": 0.02}}, None, {}),
    "moving cars (4)": ({"scene_params": {"n_moving_cars": 4}}, None, {}),
    "scene: room": ({"scene": "room", "scene_params": {}}, None, {}),
}


def preset_sweeps(out: Path, s: PresetSettings) -> dict[str, Any]:
    from docvo.vo.depth_sources import NoisyGroundTruthDepth

    table = make_table((0.5, 1.0, 2.0), (0.02, 0.05, 0.1), COMBINED[:2], trials=s.trials, seed=s.seed)
    sequences: dict[str, Any] = {}
    records = []
    for label, (scene_changes, noise, config_changes) in tqdm(SWEEP_ROWS.items(), desc="sweeps", disable=not s.progress):
        scene = replace(s.scene, **scene_changes)
        key = repr(asdict(scene))
        if key not in sequences:
            sequences[key] = render_study_sequence(scene)
        seq = sequences[key]
        depth = None if noise is None else NoisyGroundTruthDepth(seq, sigma=noise[0], scale_bias=noise[1], seed=s.seed)
        cfg = replace(DOCConfig(), **config_changes)
        for i in scene.pair_frames:
            records.append(run_trials(pair_from_sequence(seq, i, depth=depth), table, cfg, label=label))
    rows = {label: {"scene": replace(s.scene, **ch).scene, **ch, "depth_noise": n, "config": cc} for label, (ch, n, cc) in SWEEP_ROWS.items()}
    return write_study(out, records, s.criterion, {"preset": "sweeps", "settings": _settings_dict(s), "sweep_rows": rows})


#: The ``optimizers`` preset's configurations: label -> DOCConfig changes.
OPTIMIZER_ROWS: dict[str, dict[str, Any]] = {
    "Adam (paper)": {},
    "Adam, 60 iterations": {"iterations": 60},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
    "Levenberg-Marquardt, Huber": {"optimizer": "levenberg-marquardt", "robust": "huber"},
    "Adam, 3 levels": {"pyramid_levels": 3},
    "Gauss-Newton, 3 levels": {"optimizer": "gauss-newton", "pyramid_levels": 3},
    "Levenberg-Marquardt, 3 levels": {"optimizer": "levenberg-marquardt", "pyramid_levels": 3},
}


def preset_optimizers(out: Path, s: PresetSettings) -> dict[str, Any]:
    seq = render_study_sequence(s.scene)
    pairs = [pair_from_sequence(seq, i) for i in s.scene.pair_frames]
    table = make_table(ROTATION_DEG, TRANSLATION_M, COMBINED, trials=s.trials, seed=s.seed)
    from docvo.correction.pyramid import max_pyramid_levels

    # Pyramid rows keep their label; on images too small for 3 levels they use the most that fit
    # (the summary's config records the levels used).
    fit = max_pyramid_levels(s.scene.size[1], s.scene.size[0])
    configs = {}
    for label, changes in OPTIMIZER_ROWS.items():
        ch = {**changes, "pyramid_levels": min(changes.get("pyramid_levels", 1), fit)}
        configs[label] = ("doc", replace(DOCConfig(), **ch))
    records = _run_configs(pairs, table, configs, s.progress)
    doc = write_study(out, records, s.criterion, {"preset": "optimizers", "settings": _settings_dict(s)})
    plot_error_per_iteration(doc["configurations"], out / "error_vs_time.png", against="time")
    return doc


#: ``optimizers-sequence``: optimisers (DOCConfig changes), pyramid depths, scenes and pose-noise
#: models.  The demo's noise (``PoseNoise()``: 5 % scale bias, 0.15 deg and 2 cm per axis and frame)
#: is inside every optimiser's basin; three times its random part probes the basin's edge.
SEQUENCE_OPTIMIZERS: dict[str, dict[str, Any]] = {
    "Adam": {},
    "Gauss-Newton": {"optimizer": "gauss-newton"},
    "Levenberg-Marquardt": {"optimizer": "levenberg-marquardt"},
}
SEQUENCE_PYRAMID_LEVELS = (1, 3)
SEQUENCE_SCENES = ("street", "room")
SEQUENCE_NOISE: dict[str, dict[str, float]] = {
    "demo noise": {"scale_bias": 0.05, "rotation_deg": 0.15, "translation_m": 0.02},
    "3x noise": {"scale_bias": 0.05, "rotation_deg": 0.45, "translation_m": 0.06},
}
SEQUENCE_CSV_COLUMNS = (
    "scene", "noise", "method", "optimizer", "levels", "rte_percent", "rre_deg_per_100m", "ate_rmse_m",
    "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "fell_back", "seconds",
)


_SHORT_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5)


def sequence_segment_lengths(gt_w_c: np.ndarray) -> tuple[float, ...]:
    """:func:`docvo.metrics.trajectory.default_segment_lengths`, extended to paths under 13 m (a 40-frame room
    walk is about 1.4 m): ``step * (1..8)`` with ``step`` the largest of 0.01, 0.02, 0.05, 0.1, 0.2,
    0.25, 0.5 m such that ``8 step <= 0.6 * path length`` (0.01 m if none)."""
    from docvo.metrics.trajectory import path_distances
    from docvo.metrics.trajectory import default_segment_lengths

    length = float(path_distances(np.asarray(gt_w_c, dtype=np.float64))[-1])
    if 8 * 1.0 <= 0.6 * length:
        return default_segment_lengths(gt_w_c)
    fitting = [st for st in _SHORT_STEPS if 8 * st <= 0.6 * length]
    step = fitting[-1] if fitting else _SHORT_STEPS[0]
    return tuple(round(step * k, 6) for k in range(1, 9))


def _sequence_label(scene: str, noise: str, method: str, optimizer: str | None, levels: int | None) -> str:
    if method == "none":
        return f"{scene}, {noise}: initial poses"
    return f"{scene}, {noise}: {method.upper()} {optimizer}, {levels} level{'s' if levels != 1 else ''}"


def preset_optimizers_sequence(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Whole-sequence accuracy of each optimiser with and without a pyramid (the renderer's exact
    depth and explainability mask, every run of a scene and noise model from the same initial poses).

    The pyramid has ``SEQUENCE_PYRAMID_LEVELS[-1]`` levels, or fewer where the image is too small
    (the row records the levels used), with ``DOCConfig().iterations`` per level."""
    import csv
    import io
    import time

    from docvo.data.atomic import write_bytes_atomic
    from docvo.vo.depth_sources import GroundTruthDepth
    from docvo.metrics.trajectory import evaluate
    from docvo.vo.pipeline import run_sequence
    from docvo.vo.pose_sources import NoisyGroundTruthPoses, PoseNoise
    from docvo.correction.pyramid import max_pyramid_levels

    W, H = s.scene.size
    levels = sorted({min(n, max_pyramid_levels(H, W)) for n in SEQUENCE_PYRAMID_LEVELS})
    rows: dict[str, dict[str, Any]] = {}
    scenes_used: dict[str, Any] = {}
    jobs = [
        (sc, nz, m, o, lv)
        for sc in SEQUENCE_SCENES for nz in SEQUENCE_NOISE for m in ("doc", "doc+") for o in SEQUENCE_OPTIMIZERS for lv in levels
    ]
    bar = tqdm(total=len(jobs), desc="optimizers-sequence", unit="run", disable=not s.progress)
    for scene_name in SEQUENCE_SCENES:
        scene = replace(s.scene, scene=scene_name, frames=s.sequence_frames, scene_params={} if scene_name != s.scene.scene else s.scene.scene_params)
        seq = render_study_sequence(scene)
        scenes_used[scene_name] = {**asdict(scene), "size": list(scene.size)}
        gt = np.asarray(seq.poses, dtype=np.float64)
        lengths = sequence_segment_lengths(gt)
        depth = GroundTruthDepth(seq)
        for noise_name, noise in SEQUENCE_NOISE.items():
            init = NoisyGroundTruthPoses(gt, PoseNoise(**noise), seed=s.seed)
            base = evaluate(gt, run_sequence(seq, "none", None, init, progress=False).poses, lengths, "se3").to_dict()
            rows[_sequence_label(scene_name, noise_name, "none", None, None)] = {
                **base, "scene": scene_name, "noise": noise_name, "method": "none", "optimizer": None, "levels": None, "fell_back": 0, "seconds": 0.0,
            }
            for method in ("doc", "doc+"):
                for opt_name, changes in SEQUENCE_OPTIMIZERS.items():
                    for lv in levels:
                        cfg = replace(DOCConfig(), **changes, pyramid_levels=lv)
                        t0 = time.perf_counter()
                        run = run_sequence(seq, method, depth, init, cfg, progress=False)
                        seconds = time.perf_counter() - t0
                        rows[_sequence_label(scene_name, noise_name, method, opt_name, lv)] = {
                            **evaluate(gt, run.poses, lengths, "se3").to_dict(), "scene": scene_name, "noise": noise_name,
                            "method": method, "optimizer": cfg.optimizer, "levels": lv, "fell_back": int(run.fell_back.sum()),
                            "seconds": seconds, "segment_lengths_m": list(lengths),
                        }
                        bar.update()
    bar.close()
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SEQUENCE_CSV_COLUMNS)
    for r in rows.values():
        w.writerow([r["scene"], r["noise"], r["method"], r["optimizer"] or "", r["levels"] or "", f"{r['rte_percent']:.6g}",
                    f"{r['rre_deg_per_100m']:.6g}", f"{r['ate']['rmse']:.6g}", f"{r['rpe_trans']['rmse']:.6g}",
                    f"{r['rpe_rot']['rmse']:.6g}", r["fell_back"], f"{r['seconds']:.3f}"])
    prepare_output_dir(out)
    write_bytes_atomic(out / "optimizers_sequence.csv", buf.getvalue().encode())
    doc = {
        "preset": "optimizers-sequence", "settings": _settings_dict(s), "scenes": scenes_used, "pose_noise": SEQUENCE_NOISE,
        "pyramid_levels": levels, "optimizers": SEQUENCE_OPTIMIZERS, "depth": "ground truth (with its explainability mask)",
        "alignment": "se3", "rows": rows,
    }
    write_json_atomic(out / "optimizers_sequence.json", doc)
    plot_sequence_accuracy(rows, out / "optimizers_sequence.png")
    return doc


def plot_sequence_accuracy(rows: dict[str, dict[str, Any]], path: Path) -> None:
    """RTE (%) and ATE (m) per configuration: one panel per (scene, noise) and metric, one bar group
    per method and optimiser, pyramid depths side by side, the initial poses as a dashed line."""
    from docvo.viz.figures import new_figure, save_figure

    groups = list(dict.fromkeys((r["scene"], r["noise"]) for r in rows.values()))
    opts = list(dict.fromkeys(r["optimizer"] for r in rows.values() if r["method"] != "none"))
    levels = sorted({r["levels"] for r in rows.values() if r["method"] != "none"})
    names = {"adam": "Adam", "gauss-newton": "GN", "levenberg-marquardt": "LM"}
    fig = new_figure(figsize=(4.6 * len(groups), 6.2))
    axes = fig.subplots(2, len(groups), squeeze=False)
    width = 0.8 / max(len(levels), 1)
    for col, (scene, noise) in enumerate(groups):
        sel = [r for r in rows.values() if r["scene"] == scene and r["noise"] == noise]
        base = next(r for r in sel if r["method"] == "none")
        ticks = [(m, o) for m in ("doc", "doc+") for o in opts]
        for row_i, (metric, label) in enumerate(((lambda r: r["rte_percent"], "RTE (%)"), (lambda r: r["ate"]["rmse"], "ATE RMSE (m)"))):
            ax = axes[row_i][col]
            for k, lv in enumerate(levels):
                vals = [next((metric(r) for r in sel if r["method"] == m and r["optimizer"] == o and r["levels"] == lv), np.nan) for m, o in ticks]
                ax.bar(np.arange(len(ticks)) + (k - (len(levels) - 1) / 2) * width, vals, width, label=f"{lv} level{'s' if lv != 1 else ''}", color=f"C{k}")
            ax.axhline(metric(base), color="k", ls="--", lw=0.8, label="initial poses")
            ax.set_xticks(range(len(ticks)), [f"{m.upper()}\n{names.get(o, o)}" for m, o in ticks], fontsize=7)
            ax.set(ylabel=label, yscale="log")
            ax.set_title(f"{scene}, {noise}", fontsize=9)
            ax.grid(alpha=0.3, axis="y")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def _settings_dict(s: PresetSettings) -> dict[str, Any]:
    d = asdict(s)
    d["scene"]["size"] = list(s.scene.size)
    return d


PRESETS: dict[str, Callable[[Path, PresetSettings], dict[str, Any]]] = {
    "basin": preset_basin,
    "lr": preset_lr,
    "masks": preset_masks,
    "ablation": preset_ablation,
    "sweeps": preset_sweeps,
    "optimizers": preset_optimizers,
    "optimizers-sequence": preset_optimizers_sequence,
}


def run_preset(name: str, out: str | Path, settings: PresetSettings = PresetSettings()) -> dict[str, Any]:
    """Run preset ``name`` into ``out``; unknown names fail with the list."""
    if name not in PRESETS:
        raise ValueError(f"unknown study preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name](Path(out), settings)
