"""``docvo study``: a named convergence study (:mod:`docvo.study.registry`) as a campaign over
(scene, seed) cells, on local worker processes or an existing Dask cluster."""

from __future__ import annotations

import argparse
import sys
import time

from docvo.cli.options import add_threads, defaults, image_size, key_value, positive_int, set_threads
from docvo.study.execution import Execution, default_workers
from docvo.study.intervals import Interval
from docvo.study.presets.settings import PresetSettings, StudyScene
from docvo.study.registry import PRESETS, run_preset
from docvo.study.seeds import TUNING_SEEDS, parse_seeds
from docvo.study.success import SuccessCriterion

HELP = f"convergence studies ({', '.join(PRESETS)})"
DESCRIPTION = ("Run a study preset over every (scene, seed) cell: CSV per trial, summary.json and summary.md with "
               "intervals, paired comparisons and verdicts, PNG plots (ablation: Table III rows as whole-sequence runs, "
               "ablation.json). Finished cells are kept in OUT/cells/, so a rerun computes only the missing ones.\n\npresets:\n"
               + "\n".join(f"  {name:<21} {preset.description}" for name, preset in PRESETS.items()))


def configure(p: argparse.ArgumentParser) -> None:
    scene, settings, success = defaults(StudyScene), defaults(PresetSettings), defaults(SuccessCriterion)
    p.add_argument("--preset", required=True, choices=tuple(PRESETS), help="which study")
    p.add_argument("--scene", nargs="+", default=None,
                   help="scene or scene-variant names, e.g. street street-occluders (default: the preset's own; "
                        "masks and ablation: street street-occluders street-traffic; optimizers-sequence and equal-time-sequence: street room)")
    p.add_argument("--seeds", nargs="+", default=["0"], metavar="SEEDS",
                   help="seeds of the evaluation cells: 0-15, 0,3,5 or 7 (each seeds its scene, perturbations and noise)")
    p.add_argument("--tuning-seeds", nargs="+", default=[f"{TUNING_SEEDS[0]}-{TUNING_SEEDS[-1]}"], metavar="SEEDS",
                   help="seeds on which a preset that chooses a value (lr) chooses it; never the demo's (0) or the networks' (1-4)")
    p.add_argument("--frames", type=positive_int, default=scene["frames"], help="frames rendered for the pair/triplet presets")
    p.add_argument("--sequence-frames", type=int, default=settings["sequence_frames"], help="frames of the whole-sequence presets' runs")
    p.add_argument("--size", type=image_size, default="{}x{}".format(*scene["size"]), help="image size WIDTHxHEIGHT")
    p.add_argument("--pairs", type=int, nargs="+", default=list(scene["pair_frames"]),
                   help="frames i whose pairs (i-1, i) / triplets are studied")
    p.add_argument("--trials", type=positive_int, default=settings["trials"], help="perturbations per magnitude and cell")
    p.add_argument("--method", action="append", default=[], metavar="SPEC",
                   help="an extra method run beside the preset's rows (basin, masks, optimizers; repeatable): a built-in name "
                        "(doc, doc+, gauss-newton, levenberg-marquardt, doc+gauss-newton) or an import path package.module:Name "
                        "or path/to/file.py:Name (docvo.correction.method_interface)")
    p.add_argument("--scene-param", type=key_value, action="append", default=[], metavar="KEY=VALUE",
                   help="parameter of the first --scene, e.g. n_moving_cars=4 (masks and ablation default to 4 moving cars on a street)")
    p.add_argument("--success-rot-deg", type=float, default=success["rot_deg"], help="success threshold on the final rotation error")
    p.add_argument("--success-trans-m", type=float, default=success["trans_m"], help="success threshold on the final translation error")
    p.add_argument("--workers", type=int, default=default_workers(),
                   help="local worker processes, one thread each (default: the usable cores); 0 = in this process")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the cells on an existing Dask cluster (e.g. tcp://host:8786) instead of local workers")
    add_threads(p, "torch CPU threads of this process (each cell runs on one thread, in any mode)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--out", default=None, help="output directory (default: out/study/PRESET)")


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    set_threads(args.threads)
    scenes = tuple(args.scene) if args.scene else None
    template = StudyScene(scene=scenes[0] if scenes else StudyScene().scene, frames=args.frames, size=args.size,
                          scene_params=dict(args.scene_param), pair_frames=tuple(args.pairs))
    if max(template.pair_frames) >= template.frames or min(template.pair_frames) < 2:
        raise ValueError(f"--pairs must lie in [2, --frames - 1] = [2, {template.frames - 1}], got {list(template.pair_frames)}")
    settings = PresetSettings(scene=template, scenes=scenes, seeds=parse_seeds(args.seeds), tuning_seeds=parse_seeds(args.tuning_seeds),
                              trials=args.trials, criterion=SuccessCriterion(args.success_rot_deg, args.success_trans_m),
                              sequence_frames=args.sequence_frames, methods=tuple(args.method), progress=not args.no_progress)
    execution = Execution(workers=args.workers, scheduler=args.scheduler, progress=not args.no_progress)
    out = args.out or f"out/study/{args.preset}"
    doc = run_preset(args.preset, out, settings, execution)
    print_summary(doc)
    print(f"outputs in {out}/ (wall time {time.perf_counter() - started:.0f} s)")
    failures = doc.get("method_failures", [])
    for f in failures[:20]:
        print(f"docvo study: {f}", file=sys.stderr)
    if failures:
        more = f" ({len(failures) - 20} more in summary.json)" if len(failures) > 20 else ""
        print(f"docvo study: {len(failures)} hypotheses failed (counted as not converged){more}", file=sys.stderr)
        return 1
    return 0


def print_summary(doc: dict) -> None:
    """The pooled figures with their intervals, the verdicts, and the learning-rate choice."""
    cells = doc.get("cells", [])
    if "configurations" in doc:
        print(f"pooled over {len(cells)} cell{'s' if len(cells) != 1 else ''} ({', '.join(cells)}); success with a Wilson 95 % interval:")
    for label, c in doc.get("configurations", {}).items():
        print(f"  {label:<34} success {Interval.from_dict(c['success_interval']).format('.1f', scale=100, unit=' %'):<26} "
              f"median final error {c['median_final_rot_deg']:.3f} deg, {c['median_final_trans_m']:.4f} m")
    if "learning_rate" in doc:
        lr = doc["learning_rate"]
        print(f"chosen learning rate on the tuning seeds {lr['tuning_seeds']}: {lr['chosen_lr']:g} ({lr['rule']}); "
              f"DOCConfig's default: {lr['default_lr']:g}")
    for scene, v in doc.get("per_scene", {}).items():
        print(f"{scene}: mean over {len(v['cells'])} cells with a bootstrap 95 % interval:")
        for label, r in v["rows"].items():
            print(f"  {label:<44} RTE {Interval.from_dict(r['metrics']['rte_percent']).format('.3g', unit=' %')}  "
                  f"ATE {Interval.from_dict(r['metrics']['ate_rmse_m']).format('.3g', unit=' m')}")
        for d in v.get("verdicts", []):
            print(f"  verdict: {d['statement'] or d['claim']} [{d['metric']}]: {d['verdict']}")
    for scene, v in doc.get("variants", {}).items():
        shares = ", ".join(f"{k.replace('_', ' ')} {100 * v['shares'][k]['estimate']:.2f} %"
                           for k in ("occluded", "occluded_within_dm5", "dynamic", "glossy"))
        print(f"{scene} ({len(v['cells'])} cells): pixels {shares}")
        for key, m in v["masks"].items():
            p_, r_ = m["precision"]["estimate"], m["recall"]["estimate"]
            print(f"  {key:<42} precision {'-' if p_ is None else f'{100 * p_:.1f} %':>8}  recall {'-' if r_ is None else f'{100 * r_:.1f} %':>8}")
    for v in doc.get("verdicts", []):
        print(f"verdict: {v['statement'] or v['claim']} [{v['metric']}]: {v['verdict']}")
