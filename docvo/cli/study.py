"""``docvo study``: a named convergence study (:mod:`docvo.study.registry`) as a campaign over
(scene, seed) cells, on local worker processes or an existing Dask cluster; ``--report-only`` redraws
a study's reports from its stored cells."""

from __future__ import annotations

import argparse
import sys
import time

from docvo.cli.options import add_threads, defaults, key_value, positive_int, render_size, set_threads
from docvo.study.execution import Execution, default_workers
from docvo.study.registry import PRESETS, report_preset, run_preset
from docvo.study.seeds import TUNING_SEEDS, parse_seeds
from docvo.study.settings import PresetSettings, StudyScene
from docvo.study.success import SuccessCriterion

HELP = f"convergence studies ({', '.join(PRESETS)})"
DESCRIPTION = ("Run a study preset over every (scene, seed) cell and write its report: CSV per trial or run, a JSON document and "
               "Markdown with intervals, paired comparisons and verdicts, PNG plots. Finished cells are kept in OUT/cells/, so a "
               "rerun computes only the missing ones, and --report-only redraws the report from them.\n\npresets:\n"
               + "\n".join(f"  {name:<21} {p.description}\n  {'':<21} scenes: {' '.join(p.default_scenes)}; document: {p.document}"
                           for name, p in PRESETS.items()))


def _default_scenes() -> str:
    """The presets grouped by their default scenes, e.g. ``basin, lr: street; masks, ablation: street street-occluders``."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for name, p in PRESETS.items():
        groups.setdefault(p.default_scenes, []).append(name)
    return "; ".join(f"{', '.join(names)}: {' '.join(scenes)}" for scenes, names in groups.items())


def configure(p: argparse.ArgumentParser) -> None:
    scene, settings, success = defaults(StudyScene), defaults(PresetSettings), defaults(SuccessCriterion)
    p.add_argument("--preset", required=True, choices=tuple(PRESETS), help="which study")
    p.add_argument("--scene", nargs="+", default=None,
                   help=f"scene or scene-variant names, e.g. street street-occluders (default: the preset's own; {_default_scenes()})")
    p.add_argument("--seeds", nargs="+", default=["0"], metavar="SEEDS",
                   help="seeds of the evaluation cells: 0-15, 0,3,5 or 7 (each seeds its scene, perturbations and noise)")
    p.add_argument("--tuning-seeds", nargs="+", default=[f"{TUNING_SEEDS[0]}-{TUNING_SEEDS[-1]}"], metavar="SEEDS",
                   help="seeds on which a preset that chooses a value (lr) chooses it; never the demo's (0) or the networks' (1-4)")
    p.add_argument("--frames", type=positive_int, default=scene["frames"], help="frames rendered for the pair/triplet presets")
    p.add_argument("--sequence-frames", type=positive_int, default=settings["sequence_frames"], help="frames of the whole-sequence presets' runs")
    p.add_argument("--size", type=render_size, default="{}x{}".format(*scene["size"]), help="image size WIDTHxHEIGHT")
    p.add_argument("--pairs", type=int, nargs="+", default=list(scene["pair_frames"]),
                   help="frames i whose pairs (i-1, i) / triplets are studied")
    p.add_argument("--trials", type=positive_int, default=settings["trials"], help="perturbations per magnitude and cell")
    p.add_argument("--method", action="append", default=[], metavar="SPEC",
                   help=f"an extra method run beside the preset's rows ({', '.join(n for n, p in PRESETS.items() if p.takes_methods)}; "
                        "repeatable): a built-in name "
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
    p.add_argument("--report-only", action="store_true",
                   help="compute nothing: write the report again from the cells stored in OUT/cells/ by a run with the same settings "
                        "(an error lists the cells that are missing)")
    p.add_argument("--plan", action="store_true",
                   help="as --report-only, then print how many cells each claim needs for 80 %% power at its margin, from "
                        "these (pilot) cells' per-cell differences")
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
    if args.report_only or args.plan:
        doc = report_preset(args.preset, out, settings)
    else:
        doc = run_preset(args.preset, out, settings, execution)
    print_summary(args.preset, doc)
    if args.plan:
        from docvo.study.plan import plan_lines

        print("plan (cells for 80 % power at each claim's margin, two-sided t at the family's Bonferroni level):")
        for line in plan_lines(doc):
            print(line)
    print(f"outputs in {out}/ (wall time {time.perf_counter() - started:.0f} s)")
    failures = doc.get("method_failures", [])
    for f in failures[:20]:
        print(f"docvo study: {f}", file=sys.stderr)
    if failures:
        more = f" ({len(failures) - 20} more in summary.json)" if len(failures) > 20 else ""
        print(f"docvo study: {len(failures)} hypotheses failed (counted as not converged){more}", file=sys.stderr)
        return 1
    return 0


def print_summary(preset: str, doc: dict) -> None:
    """The lines the preset's report gives for its document (its ``summary_lines``)."""
    from docvo.study.campaign import summary_lines

    for line in summary_lines(preset, doc):
        print(line)
