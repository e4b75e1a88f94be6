"""The preset registry: torch-free to import; every named preset is a package of
docvo.study.presets with a cell module (``cell(s, scene)``) and a report module
(``report(out, s, cells)``, ``summary_lines(doc)``), its default scenes and report files listed in
the registry; the study signature is derived from those files."""

import importlib
import inspect
import subprocess
import sys

import pytest

from docvo.study.registry import PRESETS, preset, run_preset


def test_registry_imports_without_torch():
    code = "import sys, docvo.study.registry, docvo.study.settings; assert 'torch' not in sys.modules, 'torch'"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_has_a_description_scenes_files_and_the_campaign_protocol(name):
    """One-line description; default scenes and report files (the JSON document first); a cell
    function of (settings, scene); a report of (out, settings, cells) and its summary lines."""
    p = PRESETS[name]
    assert p.description and "\n" not in p.description
    assert p.default_scenes and all(isinstance(s, str) for s in p.default_scenes)
    assert p.document.endswith(".json") and len(set(p.report_files)) == len(p.report_files)
    cell = importlib.import_module(f"docvo.study.presets.{p.package}.cell")
    report = importlib.import_module(f"docvo.study.presets.{p.package}.report")
    assert len(inspect.signature(cell.cell).parameters) == 2
    assert len(inspect.signature(report.report).parameters) == 3
    assert len(inspect.signature(report.summary_lines).parameters) == 1


def test_the_study_signature_is_the_cell_store_and_every_document():
    from docvo.study.campaign import CELLS_DIR, STUDY_SIGNATURE

    assert STUDY_SIGNATURE == (CELLS_DIR, "summary.json", "mask_quality.json", "ablation.json", "optimizers_sequence.json",
                               "equal_time_sequence.json")


def test_unknown_preset_names_the_choices(tmp_path):
    with pytest.raises(ValueError, match="unknown study preset 'nope'; choose one of basin, lr, masks"):
        run_preset("nope", tmp_path)
    with pytest.raises(ValueError, match="unknown study preset 'nope'"):
        preset("nope")
