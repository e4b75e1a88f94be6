"""The named studies (``docvo study --preset NAME``): names, one-line descriptions, and the dispatcher.

Torch-free: the CLI derives its ``--preset`` choices and help from :data:`PRESETS`; a preset's
module (under :mod:`docvo.study.presets`) is imported only when it runs.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from docvo.study.presets.settings import PresetSettings


@dataclass(frozen=True)
class StudyPreset:
    """One named study: what it measures (one line) and the module of :mod:`docvo.study.presets`
    whose ``run(out, settings) -> dict`` runs it."""

    description: str
    module: str


PRESETS: dict[str, StudyPreset] = {
    "basin": StudyPreset("frequency of convergence against perturbation size for DOC variants and DOC+, and the energy's own minimum", "basin"),
    "lr": StudyPreset("the basin table over a log grid of Adam rates, recommending one", "learning_rate"),
    "masks": StudyPreset("occlusion and explainability masks on a street with moving cars, and their precision/recall", "masks"),
    "ablation": StudyPreset("the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE)", "ablation"),
    "sweeps": StudyPreset("loss, depth noise, photometric nuisances and scene on one basin table", "sweeps"),
    "optimizers": StudyPreset("Adam, Gauss-Newton and Levenberg-Marquardt, with and without a pyramid, on the basin table", "optimizers"),
    "optimizers-sequence": StudyPreset("each optimiser, with and without a pyramid, over whole street and room sequences", "optimizers_sequence"),
}


def run_preset(name: str, out: str | Path, settings: PresetSettings = PresetSettings()) -> dict[str, Any]:
    """Run preset ``name`` into directory ``out`` and return the document it wrote; unknown names
    fail with the list."""
    if name not in PRESETS:
        raise ValueError(f"unknown study preset {name!r}; choose one of {', '.join(PRESETS)}")
    module = importlib.import_module(f"docvo.study.presets.{PRESETS[name].module}")
    return module.run(Path(out), settings)
