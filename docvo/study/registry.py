"""The named studies (``docvo study --preset NAME``): names, one-line descriptions, and the dispatcher.

Torch-free: the CLI derives its ``--preset`` choices and help from :data:`PRESETS`; a preset's
module (under :mod:`docvo.study.presets`) is imported only when it runs, as a campaign of
(scene, seed) cells (:mod:`docvo.study.campaign`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from docvo.study.presets.settings import PresetSettings


@dataclass(frozen=True)
class StudyPreset:
    """One named study: what it measures (one line) and the module of :mod:`docvo.study.presets`
    that runs it (``DEFAULT_SCENES``, ``cell``, ``report``: see :mod:`docvo.study.campaign`)."""

    description: str
    module: str


PRESETS: dict[str, StudyPreset] = {
    "basin": StudyPreset("frequency of convergence against perturbation size for DOC variants and DOC+, and the energy's own minimum", "basin"),
    "lr": StudyPreset("the basin table over a log grid of Adam rates: one chosen on tuning seeds, reported on held-out ones", "learning_rate"),
    "masks": StudyPreset("success rates under each mask (and d_m) on the street and its mask variants", "masks"),
    "mask-quality": StudyPreset("precision and recall of every mask against the exact masks, per scene variant", "mask_quality"),
    "ablation": StudyPreset("the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE), with verdicts on its claims", "ablation"),
    "sweeps": StudyPreset("loss, depth noise, photometric nuisances and scene on one basin table", "sweeps"),
    "optimizers": StudyPreset("Adam, Gauss-Newton and Levenberg-Marquardt, with and without a pyramid, on the basin table", "optimizers"),
    "optimizers-sequence": StudyPreset("each optimiser, with and without a pyramid, over whole street and room sequences", "optimizers_sequence"),
    "equal-time-sequence": StudyPreset("DOC with Adam (20, 60 and 100 iterations), Gauss-Newton and LM on 3 levels over whole street and room "
                                       "sequences: accuracy against wall time per frame", "equal_time_sequence"),
}


def run_preset(name: str, out: str | Path, settings: PresetSettings = PresetSettings(), execution: Any = None) -> dict[str, Any]:
    """Run preset ``name`` over every (scene, seed) cell of ``settings`` into directory ``out`` and
    return the document it wrote; unknown names fail with the list.

    ``execution`` (a :class:`docvo.study.execution.Execution`) says where the cells run: by default
    local worker processes, one per core.
    """
    if name not in PRESETS:
        raise ValueError(f"unknown study preset {name!r}; choose one of {', '.join(PRESETS)}")
    from docvo.study.campaign import run_campaign
    from docvo.study.execution import Execution

    return run_campaign(PRESETS[name].module, out, settings, execution or Execution())
