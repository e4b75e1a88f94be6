"""``optimizers``: Adam (the paper; also with 60 iterations), Gauss-Newton and Levenberg-Marquardt
(truncation and Huber IRLS weights), and each optimiser on a 3-level pyramid, on the basin table;
the summary's ``seconds`` give the wall time of each, and ``error_vs_time.png`` the mean error
against wall time."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.study.perturbations import make_table
from docvo.study.presets.settings import COMBINED, ROTATION_DEG, TRANSLATION_M, PresetSettings, StudyScene, render_study_sequence, settings_record
from docvo.study.problems import pair_from_sequence
from docvo.study.report import timings, write_study
from docvo.study.trials import with_methods, run_configurations, tag_cell
from docvo.viz.study_plots import plot_error_per_iteration

#: ``--method`` rows run beside the preset's own (:func:`docvo.study.trials.with_methods`).
TAKES_METHODS = True
DEFAULT_SCENES = ("street",)

#: The configurations: label -> DOCConfig changes.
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


def configurations(size: tuple[int, int]) -> dict[str, tuple[str, DOCConfig]]:
    """The rows at image ``size`` (W, H).  Pyramid rows keep their label; on images too small for 3
    levels they use the most that fit (the summary's config records the levels used)."""
    fit = max_pyramid_levels(size[1], size[0])
    configs = {}
    for label, changes in OPTIMIZER_ROWS.items():
        ch = {**changes, "pyramid_levels": min(changes.get("pyramid_levels", 1), fit)}
        configs[label] = ("doc", replace(DOCConfig(), **ch))
    return configs


def cell(s: PresetSettings, scene: StudyScene) -> dict[str, Any]:
    """One cell: every optimiser row on the cell's pairs and the full basin table."""
    seq = render_study_sequence(scene)
    pairs = [pair_from_sequence(seq, i) for i in scene.pair_frames]
    table = make_table(ROTATION_DEG, TRANSLATION_M, COMBINED, trials=s.trials, seed=scene.seed)
    records = run_configurations(pairs, table, with_methods(configurations(scene.size), s.methods), False)
    return {"records": tag_cell(records, scene.scene, scene.seed)}


def report(out: Path, s: PresetSettings, done: list[tuple[StudyScene, dict[str, Any]]]) -> dict[str, Any]:
    """Write the optimiser study and ``error_vs_time.png`` (from ``timings.json``) into ``out``."""
    records = [r for _, c in done for r in c["records"]]
    doc = write_study(out, records, s.criterion, {"preset": "optimizers", "settings": settings_record(s)},
                      title="optimizers: success over the basin table")
    seconds = timings(records)
    timed = {label: {**c, "seconds": seconds[label]["seconds"]} for label, c in doc["configurations"].items()}
    plot_error_per_iteration(timed, out / "error_vs_time.png", against="time")
    return doc
