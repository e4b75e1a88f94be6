"""``docvo study``: a named convergence study (:mod:`docvo.study.registry`) on a rendered scene."""

from __future__ import annotations

import argparse
import time

from docvo.cli.options import add_threads, defaults, image_size, key_value, set_threads
from docvo.study.presets.settings import PresetSettings, StudyScene
from docvo.study.registry import PRESETS, run_preset
from docvo.study.success import SuccessCriterion

HELP = f"convergence studies ({', '.join(PRESETS)})"
DESCRIPTION = ("Run a study preset on a rendered scene: CSV per trial, summary.json and PNG plots "
               "(ablation: Table III rows as whole-sequence runs, ablation.json).\n\npresets:\n"
               + "\n".join(f"  {name:<21} {preset.description}" for name, preset in PRESETS.items()))


def configure(p: argparse.ArgumentParser) -> None:
    scene, settings, success = defaults(StudyScene), defaults(PresetSettings), defaults(SuccessCriterion)
    p.add_argument("--preset", required=True, choices=tuple(PRESETS), help="which study")
    p.add_argument("--scene", default=scene["scene"], help="scene name")
    p.add_argument("--frames", type=int, default=scene["frames"], help="frames rendered for the pair/triplet presets")
    p.add_argument("--sequence-frames", type=int, default=settings["sequence_frames"], help="frames of the ablation's whole-sequence runs")
    p.add_argument("--size", type=image_size, default="{}x{}".format(*scene["size"]), help="image size WIDTHxHEIGHT")
    p.add_argument("--seed", type=int, default=settings["seed"], help="seed of the scene and of the perturbation table")
    p.add_argument("--pairs", type=int, nargs="+", default=list(scene["pair_frames"]),
                   help="frames i whose pairs (i-1, i) / triplets are studied")
    p.add_argument("--trials", type=int, default=settings["trials"], help="perturbations per magnitude")
    p.add_argument("--scene-param", type=key_value, action="append", default=[], metavar="KEY=VALUE",
                   help="scene parameter, e.g. n_moving_cars=4 (masks and ablation default to 4 moving cars)")
    p.add_argument("--success-rot-deg", type=float, default=success["rot_deg"], help="success threshold on the final rotation error")
    p.add_argument("--success-trans-m", type=float, default=success["trans_m"], help="success threshold on the final translation error")
    add_threads(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--out", default="out/study", help="output directory")


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    set_threads(args.threads)
    scene = StudyScene(scene=args.scene, frames=args.frames, size=args.size, seed=args.seed,
                       scene_params=dict(args.scene_param), pair_frames=tuple(args.pairs))
    if max(scene.pair_frames) >= scene.frames or min(scene.pair_frames) < 2:
        raise ValueError(f"--pairs must lie in [2, --frames - 1] = [2, {scene.frames - 1}], got {list(scene.pair_frames)}")
    settings = PresetSettings(scene=scene, trials=args.trials, seed=args.seed,
                              criterion=SuccessCriterion(args.success_rot_deg, args.success_trans_m),
                              sequence_frames=args.sequence_frames, progress=not args.no_progress)
    doc = run_preset(args.preset, args.out, settings)
    for label, c in doc.get("configurations", {}).items():
        print(f"{label:<34} success {c['success_rate']:6.1%}  median final error {c['median_final_rot_deg']:.3f} deg, "
              f"{c['median_final_trans_m']:.4f} m  ({c['seconds']:.0f} s)")
    if "learning_rate" in doc:
        print(f"chosen learning rate: {doc['learning_rate']['chosen_lr']:g} ({doc['learning_rate']['rule']})")
    for label, r in doc.get("rows", {}).items():
        print(f"{label:<28} RTE {r['rte_percent']:6.2f} %  RRE {r['rre_deg_per_100m']:6.2f} deg/100m  ATE {r['ate']['rmse']:.3f} m")
    print(f"outputs in {args.out}/ (wall time {time.perf_counter() - started:.0f} s)")
    return 0
