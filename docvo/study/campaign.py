"""A campaign: one preset over every (scene, seed) cell, each cell a task of
:mod:`docvo.study.execution` (local worker processes or an existing Dask cluster), the results
merged in cell order and reported by the preset.

A preset (:data:`docvo.study.registry.PRESETS`) is a package of :mod:`docvo.study.presets` with two
modules; the report may import the cell module, never the reverse:

* ``cell``: ``cell(settings, scene) -> result``, the work of one cell, a pure function of the *cell
  settings* (:func:`cell_settings`: the campaign's settings without its seed and scene lists) and
  the cell; optionally ``cells(settings, default_scenes) -> list[StudyScene]``, its cells (by
  default ``settings.cells(default_scenes)``; the ``lr`` preset adds its tuning seeds);
* ``report``: ``report(out, settings, cells) -> document``, the outputs from ``[(scene, result), ...]``
  in cell order, and ``summary_lines(document) -> list[str]``, what ``docvo study`` prints.

The campaign owns ``OUT`` (:func:`docvo.data.run_directory.owned_output`): a rerun replaces the
earlier report whole, only once it is complete.  A finished cell is stored in ``OUT/cells/`` under
its key with a digest of the cell settings, the cell and the code the cell runs
(:func:`cell_code_digest`: the static import closure of the preset's ``cell`` module,
:mod:`docvo.study.import_closure`), and with that provenance in plain words.  So a rerun into the
same ``--out`` computes only the cells that are missing (a campaign extended from seeds 0-7 to 0-15
computes the eight new ones); a changed setting or a change to code a cell runs (the correction,
sim, the preset's cell) never reuses a stale result, while a change to a report keeps every stored
cell.  :func:`report_campaign` redraws the reports from the stored cells alone.  A stored result
that a report cannot read and whose layout differs from the other cells' (an edited file) is named;
a run recomputes it.  The cell store is carried into every rerun and survives a stopped one, so
stopping a campaign never loses a finished cell.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import sys
from collections import Counter
from dataclasses import asdict, replace
from pathlib import Path
from types import ModuleType
from typing import Any, Callable

import numpy as np

from docvo.data.run_directory import owned_output
from docvo.memory import BYTES_PER_PIXEL_CORRECTION, BYTES_PER_TRIAL, check_memory
from docvo.study.cell_store import MISSING, CellFileError, CellStore
from docvo.study.execution import Execution, Task, run_tasks, task_digest
from docvo.study.import_closure import closure_digest
from docvo.study.registry import PRESETS, StudyPreset, preset
from docvo.study.seeds import TUNING_SEEDS
from docvo.study.settings import PresetSettings, StudyScene, settings_record

#: The cell store below a campaign's output directory.
CELLS_DIR = "cells"

#: Files that mark a folder as a campaign's output from before manifests: the cell store and each
#: preset's document.
STUDY_SIGNATURE = (CELLS_DIR, *dict.fromkeys(p.document for p in PRESETS.values()))


def cell_module_name(package: str) -> str:
    """The name of the ``cell`` module of preset package ``package``."""
    return f"docvo.study.presets.{package}.cell"


def cell_module(package: str) -> ModuleType:
    """The module ``docvo.study.presets.<package>.cell``."""
    return importlib.import_module(cell_module_name(package))


def report_module(package: str) -> ModuleType:
    """The module ``docvo.study.presets.<package>.report``."""
    return importlib.import_module(f"docvo.study.presets.{package}.report")


def cell_code_digest(package: str) -> str:
    """:func:`docvo.study.import_closure.closure_digest` of the preset's ``cell`` module: a stored
    cell computed by other code is stale, one whose report changed is not."""
    return closure_digest(cell_module_name(package))


def cell_settings(s: PresetSettings) -> PresetSettings:
    """``s`` as one cell sees it: no seed or scene lists (a cell is given its own) and no progress
    bars, so that the cell's digest and result do not depend on the rest of the campaign."""
    return replace(s, scenes=None, seeds=(0,), tuning_seeds=TUNING_SEEDS, progress=False)


def compute_cell(package: str, settings: PresetSettings, scene: StudyScene) -> Any:
    """Run one cell of preset package ``package`` (this is the task shipped to a worker: the
    package's name, the cell settings and the cell; the rendering happens on the worker)."""
    return cell_module(package).cell(settings, scene)


def campaign_cells(name: str, s: PresetSettings) -> list[StudyScene]:
    """The cells of preset ``name`` for ``s`` (its cell module's own ``cells`` if it has one)."""
    p = preset(name)
    module = cell_module(p.package)
    cells = module.cells(s, p.default_scenes) if hasattr(module, "cells") else s.cells(p.default_scenes)
    keys = [c.key for c in cells]
    if len(set(keys)) != len(keys):
        raise ValueError(f"the campaign names a cell twice: {keys}")
    return cells


def check_scenes(cells: list[StudyScene]) -> None:
    """Every cell's scene (or scene variant, :mod:`sim.variants`) exists and takes its parameters,
    checked before any worker starts (the message lists the scenes or the parameters)."""
    from sim.scenes import check_params
    from sim.variants import resolve

    for c in cells:
        scene, params, _ = resolve(c.scene, c.scene_params, c.options)
        check_params(scene, params)


def check_methods(name: str, p: StudyPreset, specs: tuple[str, ...]) -> str:
    """Every extra method of the campaign resolves here, before any worker starts (a bad import path
    fails once, with its message, not once per cell), and the preset takes methods; returns a digest
    of the methods' own code (each plug-in's module and the helper modules it imports,
    :func:`~docvo.study.import_closure.plugin_digest`), so that cells recompute when any of it changes."""
    if not specs:
        return ""
    if not p.takes_methods:
        takers = ", ".join(n for n, q in PRESETS.items() if q.takes_methods)
        raise ValueError(f"preset {name!r} runs no extra methods; --method works with the presets {takers}")
    from docvo.study.import_closure import plugin_digest
    from docvo.vo.method_registry import is_import_path, make_method, source_file

    digests = []
    for spec in specs:
        make_method(spec)
        file = source_file(spec)  # None for a built-in or registered name: the code digest covers it
        path = spec.rsplit(":", 1)[0] if is_import_path(spec) else ""
        digests.append("" if file is None else plugin_digest(file, Path(path).stem if path.endswith(".py") else path))
    return hashlib.sha256("".join(digests).encode()).hexdigest()[:16]


def cell_provenances(name: str, s: PresetSettings, cells: list[StudyScene]) -> list[dict[str, Any]]:
    """What each cell of preset ``name`` for ``s`` is computed from, in plain values: the preset
    package, the cell settings' record, the cell, the digest of the code the cell runs and of the
    extra methods' sources (checked here: :func:`check_methods`)."""
    p = preset(name)
    methods = check_methods(name, p, s.methods)
    record, code = settings_record(cell_settings(s)), cell_code_digest(p.package)
    return [{"preset": p.package, "settings": record, "cell": {**asdict(c), "size": list(c.size)}, "code": code, "methods": methods}
            for c in cells]


def _cell_digest(provenance: dict[str, Any]) -> str:
    return task_digest(provenance["preset"], provenance["settings"], provenance["cell"], provenance["code"] + provenance["methods"])


def run_campaign(name: str, out: str | Path, s: PresetSettings, execution: Execution = Execution()) -> dict[str, Any]:
    """Every cell of preset ``name`` for ``s`` (computed, or loaded from ``out/cells/``), then the
    preset's report into ``out``; returns the document the report wrote."""
    p = preset(name)
    W, H = s.scene.size  # refused before any cell starts: at least one trial per magnitude and one hypothesis
    check_memory(f"size={W}x{H}", W * H * BYTES_PER_PIXEL_CORRECTION)
    check_memory(f"trials={s.trials}", s.trials * BYTES_PER_TRIAL)
    cells = campaign_cells(name, s)
    check_scenes(cells)
    per_cell = cell_settings(s)
    tasks = [Task(key=c.key, function=compute_cell, args=(p.package, per_cell, c), digest=_cell_digest(provenance), provenance=provenance)
             for c, provenance in zip(cells, cell_provenances(name, s, cells))]
    # the campaign owns OUT (docvo.data.run_directory): a rerun with fewer seeds leaves none of the
    # earlier report's files, and the finished cells are carried into every rerun
    with owned_output(out, "study", STUDY_SIGNATURE, keep=(CELLS_DIR,)) as target:
        results = run_tasks(tasks, target / CELLS_DIR, execution, desc=f"{p.package} cells")

        def recompute(keys: list[str]) -> dict[str, Any]:  # cells whose stored result the report could not read
            again = [t for t in tasks if t.key in keys]
            fresh = run_tasks(again, None, execution, desc=f"{p.package} cells again")
            store = CellStore(target / CELLS_DIR)
            for t, r in zip(again, fresh):
                store.save(t.key, t.digest, r, t.provenance)
            return {t.key: r for t, r in zip(again, fresh)}

        return _report(p.package, target, Path(out), s, list(zip(cells, results)), recompute)


def stored_results(name: str, out: str | Path, s: PresetSettings) -> list[tuple[StudyScene, Any]]:
    """The stored result of every cell of preset ``name`` for ``s`` in ``out/cells/``, computing
    nothing.  ``ValueError`` listing the keys of cells that are missing or were stored for other
    settings or another cell; one line on stderr when some were computed by other code than this
    (their results are used: only a rerun recomputes them) or were stored without provenance (by
    docvo before provenance was recorded)."""
    cells = campaign_cells(name, s)
    provenances = cell_provenances(name, s, cells)
    folder = Path(out) / CELLS_DIR
    if not folder.is_dir():
        raise ValueError(f"no stored cells in {folder}: run the campaign first (without --report-only)")
    store = CellStore(folder)
    missing, foreign, other_code, unrecorded, results = [], [], [], [], []
    for c, expected in zip(cells, provenances):
        stored = store.read(c.key)
        if stored is MISSING:
            missing.append(c.key)
            continue
        results.append((c, stored.result))
        if stored.digest == _cell_digest(expected):
            continue
        if stored.provenance is None:
            unrecorded.append(c.key)
        elif any(stored.provenance.get(k) != expected[k] for k in ("preset", "settings", "cell")):
            foreign.append(c.key)
        else:
            other_code.append(c.key)
    if missing:
        raise ValueError(f"{len(missing)} of {len(cells)} cells are not stored in {folder}: {', '.join(missing)}")
    if foreign:
        raise ValueError(f"{len(foreign)} stored cells were computed for other settings or another cell than these "
                         f"(give the flags of the run that stored them): {', '.join(foreign)}")
    if other_code:
        print(f"docvo study: {len(other_code)} of {len(cells)} stored cells were computed by other code than this "
              f"(a rerun without --report-only recomputes them): {', '.join(other_code)}", file=sys.stderr)
    if unrecorded:
        print(f"docvo study: {len(unrecorded)} of {len(cells)} stored cells do not record their provenance "
              f"(stored before it was recorded): {', '.join(unrecorded)}", file=sys.stderr)
    return results


def report_campaign(name: str, out: str | Path, s: PresetSettings) -> dict[str, Any]:
    """The reports of preset ``name`` for ``s`` written again into ``out`` from the cells stored in
    ``out/cells/`` (:func:`stored_results`), computing no cell; returns the document."""
    p = preset(name)
    done = stored_results(name, out, s)
    with owned_output(out, "study", STUDY_SIGNATURE, keep=(CELLS_DIR,)) as target:
        return _report(p.package, target, Path(out), s, done, None)


def result_layout(result: Any) -> Any:
    """What the results of one preset's cells share whatever their numbers: the result's kind and,
    for a dict, its keys with the kind of each value (dict, list, tuple, array, a dataclass's name,
    or a plain value: lengths, numbers and text are free)."""
    def kind(x: Any) -> str:
        if isinstance(x, (dict, list, tuple)):
            return type(x).__name__
        if isinstance(x, np.ndarray):
            return "ndarray"
        if dataclasses.is_dataclass(x):
            return type(x).__name__
        return "value"

    if isinstance(result, dict):
        return "dict", tuple((repr(k), kind(v)) for k, v in result.items())
    return kind(result)


def odd_cells(done: list[tuple[StudyScene, Any]]) -> list[str]:
    """The keys of the cells whose :func:`result_layout` differs from the one most cells share
    (every cell when no layout is shared by more than half); none when all agree."""
    layouts = [result_layout(r) for _, r in done]
    common, n = Counter(layouts).most_common(1)[0] if layouts else (None, 0)
    if n == len(layouts):
        return []
    return [c.key for (c, _), layout in zip(done, layouts) if 2 * n <= len(layouts) or layout != common]


def _report(package: str, target: Path, out: Path, s: PresetSettings, done: list[tuple[StudyScene, Any]],
            recompute: Callable[[list[str]], dict[str, Any]] | None) -> dict[str, Any]:
    """The preset's report of ``done`` into ``target`` (the folder that becomes ``out``, whose cell
    files the messages name).  Stored results come from files a person may have edited, so a report
    that raises on results whose layouts differ (:func:`odd_cells`) blames those cells: a run
    (``recompute``: key -> fresh result) computes and stores them again and reports once more;
    ``--report-only`` raises :class:`CellFileError` naming their files.  When the layouts agree the
    error is the report's own (a bug), raised as it is with a note naming the cell folder."""
    report = report_module(package).report
    try:
        return report(target, s, done)
    except Exception as exc:
        odd = odd_cells(done)
        if not odd:
            exc.add_note(f"the report read the cells stored in {out / CELLS_DIR}: if one of their files was edited, delete "
                         "it and rerun to recompute it")
            raise
        store = CellStore(target / CELLS_DIR)
        files = ", ".join(str(out / CELLS_DIR / store.file(key).name) for key in odd)
        reason = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        if recompute is None:
            raise CellFileError(f"the report failed ({reason}) on stored cells whose results have another layout than the "
                                f"other cells' (edited or damaged): {files}; delete them and rerun without --report-only "
                                "to recompute them") from exc
        print(f"docvo study: the report failed ({reason}) on stored cells whose results have another layout than the "
              f"other cells' (edited or damaged); recomputing {files}", file=sys.stderr)
        fresh = recompute(odd)
        return report(target, s, [(c, fresh.get(c.key, r)) for c, r in done])


def summary_lines(name: str, doc: dict[str, Any]) -> list[str]:
    """What ``docvo study`` prints for the document ``doc`` of preset ``name``."""
    return report_module(preset(name).package).summary_lines(doc)
