"""A campaign: one preset over every (scene, seed) cell, each cell a task of
:mod:`docvo.study.execution` (local worker processes or an existing Dask cluster), the results
merged in cell order and reported by the preset.

A preset module of :mod:`docvo.study.presets` provides

* ``DEFAULT_SCENES``: the scenes used when the settings name none;
* ``cells(settings) -> list[StudyScene]`` (optional): its cells, by default
  ``settings.cells(DEFAULT_SCENES)`` (the ``lr`` preset adds its tuning seeds);
* ``cell(settings, scene) -> result``: the work of one cell, a pure function of the *cell settings*
  (:func:`cell_settings`: the campaign's settings without its seed and scene lists) and the cell;
* ``report(out, settings, cells) -> dict``: the outputs, from ``[(scene, result), ...]`` in cell order.

The campaign owns ``OUT`` (:func:`docvo.data.run_directory.owned_output`): a rerun replaces the
earlier report whole, only once it is complete.  A finished cell is stored in ``OUT/cells/`` under its key with a digest of the cell settings, the
cell and the source code cells run (:func:`code_digest`), so a rerun into the same ``--out`` computes only the cells that are
missing (a campaign extended from seeds 0-7 to 0-15 computes the eight new ones), and a changed
setting or changed code never reuses a stale result.  The cell store is carried into every rerun
and survives a stopped one, so stopping a campaign never loses a finished cell.
"""

from __future__ import annotations

import hashlib
import importlib
from dataclasses import asdict, replace
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import Any

from docvo.data.run_directory import owned_output
from docvo.memory import BYTES_PER_PIXEL_CORRECTION, BYTES_PER_TRIAL, check_memory
from docvo.study.execution import Execution, Task, run_tasks, task_digest
from docvo.study.presets.settings import PresetSettings, StudyScene, settings_record
from docvo.study.seeds import TUNING_SEEDS

#: The cell store below a campaign's output directory.
CELLS_DIR = "cells"

#: Files that mark a folder as a campaign's output from before manifests (one per kind of report).
STUDY_SIGNATURE = (CELLS_DIR, "summary.json", "ablation.json", "mask_quality.json", "optimizers_sequence.json", "equal_time_sequence.json")


def preset_module(module: str) -> ModuleType:
    """The module ``docvo.study.presets.<module>``."""
    return importlib.import_module(f"docvo.study.presets.{module}")


def cell_settings(s: PresetSettings) -> PresetSettings:
    """``s`` as one cell sees it: no seed or scene lists (a cell is given its own) and no progress
    bars, so that the cell's digest and result do not depend on the rest of the campaign."""
    return replace(s, scenes=None, seeds=(0,), tuning_seeds=TUNING_SEEDS, progress=False)


#: Sources that only turn cell results into outputs (or run the cells), never compute one: a change
#: to them keeps the stored cells valid, so a report can be redrawn without recomputing.
PRESENTATION_SOURCES = (
    "docvo/cli/", "docvo/viz/", "docvo/testing/", "docvo/study/report.py", "docvo/study/sequence_report.py",
    "docvo/study/tables.py", "docvo/study/verdicts.py", "docvo/study/intervals.py", "docvo/study/campaign.py",
    "docvo/study/execution.py", "docvo/study/cell_store.py", "docvo/study/registry.py",
)


def source_digest(packages: dict[str, Path], exclude: tuple[str, ...] = ()) -> str:
    """A hash of the ``*.py`` files under each ``name -> directory`` of ``packages``, by path and
    content, leaving out the paths ``name/...`` that start with one of ``exclude``."""
    h = hashlib.sha256()
    for package, root in packages.items():
        for f in sorted(Path(root).rglob("*.py")):
            name = f"{package}/{f.relative_to(root).as_posix()}"
            if not name.startswith(exclude):
                h.update(name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


@lru_cache(maxsize=1)
def code_digest() -> str:
    """:func:`source_digest` of the docvo and sim sources a cell can run (all but
    :data:`PRESENTATION_SOURCES`): a stored cell computed by other code is stale."""
    roots = {p: Path(importlib.import_module(p).__file__).parent for p in ("docvo", "sim")}
    return source_digest(roots, PRESENTATION_SOURCES)


def compute_cell(module: str, settings: PresetSettings, scene: StudyScene) -> Any:
    """Run one cell of preset ``module`` (this is the task shipped to a worker: the module's name,
    the cell settings and the cell; the rendering happens on the worker)."""
    return preset_module(module).cell(settings, scene)


def campaign_cells(module: ModuleType, s: PresetSettings) -> list[StudyScene]:
    """The preset's cells for ``s`` (its own ``cells`` if it has one)."""
    cells = module.cells(s) if hasattr(module, "cells") else s.cells(module.DEFAULT_SCENES)
    keys = [c.key for c in cells]
    if len(set(keys)) != len(keys):
        raise ValueError(f"the campaign names a cell twice: {keys}")
    check_scenes(cells)
    return cells


def check_scenes(cells: list[StudyScene]) -> None:
    """Every cell's scene (or scene variant, :mod:`sim.variants`) exists and takes its parameters,
    checked before any worker starts (the message lists the scenes or the parameters)."""
    from sim.scenes import check_params
    from sim.variants import resolve

    for c in cells:
        scene, params, _ = resolve(c.scene, c.scene_params, c.options)
        check_params(scene, params)


def check_methods(mod: ModuleType, module: str, specs: tuple[str, ...]) -> str:
    """Every extra method of the campaign resolves here, before any worker starts (a bad import path
    fails once, with its message, not once per cell), and the preset takes methods; returns a digest
    of the methods' source files, so that cells recompute when a method's code changes."""
    if not specs:
        return ""
    if not getattr(mod, "TAKES_METHODS", False):
        raise ValueError(f"preset module {module!r} runs no extra methods; --method works with the presets basin, masks and optimizers")
    from docvo.vo.method_registry import make_method, source_digest

    for spec in specs:
        make_method(spec)
    return hashlib.sha256("".join(source_digest(spec) for spec in specs).encode()).hexdigest()[:16]


def run_campaign(module: str, out: str | Path, s: PresetSettings, execution: Execution = Execution()) -> dict[str, Any]:
    """Every cell of preset ``module`` for ``s`` (computed, or loaded from ``out/cells/``), then the
    preset's report into ``out``; returns the document the report wrote."""
    W, H = s.scene.size  # refused before any cell starts: at least one trial per magnitude and one hypothesis
    check_memory(f"size={W}x{H}", W * H * BYTES_PER_PIXEL_CORRECTION)
    check_memory(f"trials={s.trials}", s.trials * BYTES_PER_TRIAL)
    mod = preset_module(module)
    cells = campaign_cells(mod, s)
    methods = check_methods(mod, module, s.methods)
    per_cell = cell_settings(s)
    record = settings_record(per_cell)
    tasks = [Task(key=c.key, function=compute_cell, args=(module, per_cell, c),
                  digest=task_digest(module, record, {**asdict(c), "size": list(c.size)}, code_digest() + methods))
             for c in cells]
    # the campaign owns OUT (docvo.data.run_directory): a rerun with fewer seeds leaves none of the
    # earlier report's files, and the finished cells are carried into every rerun
    with owned_output(out, "study", STUDY_SIGNATURE, keep=(CELLS_DIR,)) as target:
        results = run_tasks(tasks, target / CELLS_DIR, execution, desc=f"{module} cells")
        return mod.report(target, s, list(zip(cells, results)))
