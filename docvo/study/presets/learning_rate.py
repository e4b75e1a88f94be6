"""``lr``: the basin table over a log grid of Adam rates.  The rate is *chosen on tuning seeds*
(:data:`docvo.study.seeds.TUNING_SEEDS` by default, never the demo's or the networks' seeds) by
the rule of :func:`choose_learning_rate`, and every rate is *reported on the held-out seeds* (the
campaign's ``seeds``), with the chosen rate as the reference of the paired comparisons."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.data.atomic import write_json_atomic
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import summarise, write_study
from docvo.study.seeds import check_split
from docvo.study.trials import run_configurations, tag_cell
from docvo.viz.study_plots import plot_learning_rate_choice

DEFAULT_SCENES = ("street",)

#: Final-error margin of the learning-rate choice: a rate qualifies when its median final rotation
#: error over converged-size perturbations is at most (1 + LR_MARGIN) times the best rate's.
LR_MARGIN = 0.5
LR_GRID = (1e-4, 3e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2)


def rates() -> dict[str, float]:
    """``label -> rate`` of the grid."""
    return {f"lr={lr:g}": lr for lr in LR_GRID}


def choose_learning_rate(summary: dict[str, Any], lrs: dict[str, float]) -> dict[str, Any]:
    """Widest basin (highest overall success rate) among rates whose median final rotation error
    is within ``LR_MARGIN`` of the best rate's."""
    med = {label: summary[label]["median_final_rot_deg"] for label in lrs}
    best_err = min(med.values())
    eligible = [label for label in lrs if med[label] <= (1 + LR_MARGIN) * best_err]
    chosen = max(eligible, key=lambda label: (summary[label]["success_rate"], -med[label]))
    return {
        "chosen_lr": lrs[chosen],
        "chosen_label": chosen,
        "rule": f"highest success rate among rates with median final rotation error <= {1 + LR_MARGIN:g} x best ({best_err:.4g} deg)",
        "per_rate": {str(lrs[l]): {"success_rate": summary[l]["success_rate"], "success_interval": summary[l]["success_interval"],
                                   "median_final_rot_deg": med[l], "median_final_trans_m": summary[l]["median_final_trans_m"]} for l in lrs},
    }


def cells(s: PresetSettings) -> list[StudyScene]:
    """Tuning cells first, then the held-out (evaluation) cells; the two seed sets must not overlap."""
    check_split(s.tuning_seeds, s.seeds)
    return s.cells(DEFAULT_SCENES, s.tuning_seeds) + s.cells(DEFAULT_SCENES)


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every rate of the grid on the cell's pairs and table."""
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i) for i in scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=scene.seed)
    configs = {label: ("doc", DOCConfig(lr=lr)) for label, lr in rates().items()}
    return {"records": tag_cell(run_configurations(pairs, table, configs, False), scene.scene, scene.seed)}


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """The choice on the tuning cells (``out/tuning/``: their study), every rate on the held-out
    cells (``out/``), the held-out figures beside the tuning ones, and ``learning_rate.png``."""
    tuning = [r for sc, c in done if sc.seed in s.tuning_seeds for r in c["records"]]
    held_out = [r for sc, c in done if sc.seed not in s.tuning_seeds for r in c["records"]]
    lrs = rates()
    choice = choose_learning_rate(summarise(tuning, s.criterion), lrs)
    held = summarise(held_out, s.criterion)
    for label, lr in lrs.items():
        h = held[label]
        choice["per_rate"][str(lr)]["held_out"] = {"success_rate": h["success_rate"], "success_interval": h["success_interval"],
                                                   "median_final_rot_deg": h["median_final_rot_deg"], "median_final_trans_m": h["median_final_trans_m"]}
    choice["tuning_seeds"], choice["held_out_seeds"] = list(s.tuning_seeds), list(s.seeds)
    choice["default_lr"] = DOCConfig().lr
    tuning_doc = write_study(out / "tuning", tuning, s.criterion, {"preset": "lr", "split": "tuning", "settings": settings_record(s)},
                             title="lr, tuning seeds", reference=choice["chosen_label"])
    doc = write_study(out, held_out, s.criterion, {"preset": "lr", "split": "held-out", "settings": settings_record(s), "learning_rate": choice},
                      title=f"lr, held-out seeds (reference: the rate chosen on the tuning seeds, {choice['chosen_lr']:g})",
                      reference=choice["chosen_label"])
    write_json_atomic(out / "learning_rate.json", {"choice": choice, "tuning_cells": tuning_doc["cells"], "held_out_cells": doc["cells"]})
    plot_learning_rate_choice(out / "learning_rate.png", choice)
    return doc
