"""The named studies (``docvo study --preset NAME``): what each measures, its default scenes, the
files its report writes, and the dispatcher.

Torch-free: the CLI derives its ``--preset`` choices, its help and the signature of a study's output
folder from :data:`PRESETS`; a preset's package (under :mod:`docvo.study.presets`) is imported only
when it runs, as a campaign of (scene, seed) cells (:mod:`docvo.study.campaign`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from docvo.study.settings import PresetSettings


@dataclass(frozen=True)
class StudyPreset:
    """One named study.

    ``description``: what it measures (one line); ``package``: its package under
    :mod:`docvo.study.presets`, a ``cell`` module (the work of one cell) and a ``report`` module (the
    outputs from the cells: see :mod:`docvo.study.campaign`); ``default_scenes``: the scenes of its
    cells when the settings name none; ``report_files``: what its report writes into the output
    folder (folders end in ``/``), the JSON document it returns first; ``takes_methods``: it runs
    ``--method`` rows beside its own (:func:`docvo.study.trials.with_methods`).
    """

    description: str
    package: str
    default_scenes: tuple[str, ...]
    report_files: tuple[str, ...]
    takes_methods: bool = False

    @property
    def document(self) -> str:
        """The JSON file of the document the report returns."""
        return self.report_files[0]


#: What :func:`docvo.study.report.write_study` writes (the perturbation-table presets).
STUDY_FILES = ("summary.json", "summary.md", "trials.csv", "timings.json", "perturbations/", "convergence_frequency.png",
               "error_per_iteration.png", "paired_differences.png", "final_errors.png")
MASK_SCENES = ("street", "street-occluders", "street-traffic")
SEQUENCE_SCENES = ("street", "room")

PRESETS: dict[str, StudyPreset] = {
    "basin": StudyPreset("frequency of convergence against perturbation size for DOC variants and DOC+, and the energy's own minimum",
                         "basin", ("street",), STUDY_FILES, takes_methods=True),
    "lr": StudyPreset("the basin table over a log grid of Adam rates: one chosen on tuning seeds, reported on held-out ones",
                      "learning_rate", ("street",), (*STUDY_FILES, "tuning/", "learning_rate.json", "learning_rate.png")),
    "masks": StudyPreset("success rates under each mask (and d_m) on the street and its mask variants",
                         "masks", MASK_SCENES, STUDY_FILES, takes_methods=True),
    "mask-quality": StudyPreset("precision and recall of every mask against the exact masks, per scene variant", "mask_quality",
                                (*MASK_SCENES, "street-busy", "street-glossy", "street-exposure"),
                                ("mask_quality.json", "mask_quality.md", "mask_quality.png")),
    "ablation": StudyPreset("the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE), with verdicts on its claims",
                            "ablation", (*MASK_SCENES, "street-busy", "street-glossy", "street-exposure"), ("ablation.json", "ablation.md", "ablation_differences.png")),
    "sweeps": StudyPreset("loss, depth noise, photometric nuisances and scene on one basin table", "sweeps", ("street",), STUDY_FILES),
    "optimizers": StudyPreset("Adam, Gauss-Newton and Levenberg-Marquardt, with and without a pyramid, on the basin table",
                              "optimizers", ("street",), (*STUDY_FILES, "error_vs_time.png", "equal_time.json", "equal_time.md"),
                              takes_methods=True),
    "optimizers-sequence": StudyPreset("each optimiser, with and without a pyramid, over whole street and room sequences",
                                       "optimizers_sequence", SEQUENCE_SCENES,
                                       ("optimizers_sequence.json", "optimizers_sequence.csv", "optimizers_sequence.md",
                                        "optimizers_sequence.png", "timings.json")),
    "equal-time-sequence": StudyPreset("DOC with Adam (20, 60 and 100 iterations), Gauss-Newton and LM on 3 levels over whole street and room "
                                       "sequences: accuracy against wall time per frame", "equal_time_sequence", SEQUENCE_SCENES,
                                       ("equal_time_sequence.json", "equal_time_sequence.csv", "equal_time_sequence.md",
                                        "equal_time_sequence.png")),
}


def preset(name: str) -> StudyPreset:
    """The preset ``name``; unknown names fail with the list."""
    if name not in PRESETS:
        raise ValueError(f"unknown study preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name]


def run_preset(name: str, out: str | Path, settings: PresetSettings = PresetSettings(), execution: Any = None) -> dict[str, Any]:
    """Run preset ``name`` over every (scene, seed) cell of ``settings`` into directory ``out`` and
    return the document it wrote; unknown names fail with the list.

    ``execution`` (a :class:`docvo.study.execution.Execution`) says where the cells run: by default
    local worker processes, one per core.
    """
    from docvo.study.campaign import run_campaign
    from docvo.study.execution import Execution

    return run_campaign(name, out, settings, execution or Execution())


def report_preset(name: str, out: str | Path, settings: PresetSettings = PresetSettings()) -> dict[str, Any]:
    """Regenerate the reports of preset ``name`` in ``out`` from the cells stored in ``out/cells/``
    (computing nothing) and return the document; see :func:`docvo.study.campaign.report_campaign`."""
    from docvo.study.campaign import report_campaign

    return report_campaign(name, out, settings)
