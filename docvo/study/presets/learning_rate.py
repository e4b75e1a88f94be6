"""``lr``: the basin table over a log grid of Adam rates; recommends the rate with the widest basin
among those whose final error is within ``LR_MARGIN`` of the best."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, PresetSettings, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import summarise, write_study
from docvo.study.trials import run_configurations
from docvo.viz.study_plots import plot_learning_rate_choice

#: Final-error margin of the learning-rate choice: a rate qualifies when its median final rotation
#: error over converged-size perturbations is at most (1 + LR_MARGIN) times the best rate's.
LR_MARGIN = 0.5
LR_GRID = (1e-4, 3e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2)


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


def run(out: Path, s: PresetSettings) -> dict[str, Any]:
    """Write the learning-rate study and ``learning_rate.png`` into ``out``; the summary carries the choice."""
    seq = render_study_sequence(s.scene)
    pairs = [pair_from_sequence(seq, i) for i in s.scene.pair_frames]
    table = make_table((0.5, 1.0, 2.0, 4.0), (0.02, 0.05, 0.1, 0.2), COMBINED, trials=s.trials, seed=s.seed)
    lrs = {f"lr={lr:g}": lr for lr in LR_GRID}
    configs = {label: ("doc", DOCConfig(lr=lr)) for label, lr in lrs.items()}
    records = run_configurations(pairs, table, configs, s.progress)
    choice = choose_learning_rate(summarise(records, s.criterion), lrs)
    doc = write_study(out, records, s.criterion, {"preset": "lr", "settings": settings_record(s), "learning_rate": choice})
    plot_learning_rate_choice(out / "learning_rate.png", choice)
    return doc
