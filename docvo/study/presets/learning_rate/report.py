"""The ``lr`` report: the rate chosen on the tuning cells (:func:`choose_learning_rate`), every
rate's study on the held-out cells with the verdicts on "no rate beats the chosen one"
(:func:`choice_claims`, one family), and the figure of the choice.  Success rates are means over
cells with their t intervals (:func:`docvo.study.report.summarise`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from docvo.correction.config import DOCConfig
from docvo.data.atomic import write_json_atomic
from docvo.study.presets.learning_rate.cell import rates
from docvo.study.report import configuration_lines, summarise, write_study
from docvo.study.settings import PresetSettings, StudyScene, settings_record
from docvo.study.tables import verdict_lines
from docvo.study.verdicts import Claim
from docvo.viz.study_plots import plot_learning_rate_choice

#: Final-error margin of the learning-rate choice: a rate qualifies when its median final rotation
#: error over converged-size perturbations is at most (1 + LR_MARGIN) times the best rate's.
LR_MARGIN = 0.5

#: The held-out claim's margin: no rate of the grid beats the chosen one by this much or more (2
#: points of success per cell, the smallest difference in success that counts), declared before the
#: held-out run, never taken from the data.
CHOICE_MARGIN = 0.02


def choice_claims(chosen: str, labels: Iterable[str]) -> tuple[Claim, ...]:
    """The claim that no rate of the grid beats the chosen rate by :data:`CHOICE_MARGIN` or more:
    one non-inferiority claim of ``chosen`` against each other rate of ``labels``, judged as one
    family on the held-out cells."""
    return tuple(Claim(name="no rate beats the chosen one", statement=f"the chosen rate ({chosen}) is not worse than {label}",
                       metric="success_rate", treatment=chosen, baseline=label, better="higher", kind="non-inferiority",
                       margin=CHOICE_MARGIN)
                 for label in labels if label != chosen)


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


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """The choice on the tuning cells (``out/tuning/``: their study, no verdicts), every rate on the
    held-out cells (``out/``) with the verdicts of :func:`choice_claims`, the held-out figures beside
    the tuning ones, and ``learning_rate.png``."""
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
                      choice_claims(choice["chosen_label"], lrs),
                      title=f"lr, held-out seeds (reference: the rate chosen on the tuning seeds, {choice['chosen_lr']:g})",
                      reference=choice["chosen_label"])
    write_json_atomic(out / "learning_rate.json", {"choice": choice, "tuning_cells": tuning_doc["cells"], "held_out_cells": doc["cells"]})
    plot_learning_rate_choice(out / "learning_rate.png", choice)
    return doc


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints: every rate on the held-out cells, the choice, then the verdicts."""
    lr = doc["learning_rate"]
    choice = (f"chosen learning rate on the tuning seeds {lr['tuning_seeds']}: {lr['chosen_lr']:g} ({lr['rule']}); "
              f"DOCConfig's default: {lr['default_lr']:g}")
    return configuration_lines(doc) + [choice] + verdict_lines(doc["verdicts"])
