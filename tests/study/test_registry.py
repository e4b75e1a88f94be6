"""The preset registry: torch-free to import, and every named preset runs through a module of
docvo.study.presets with the campaign protocol (``DEFAULT_SCENES``, ``cell(s, scene)``,
``report(out, s, cells)``)."""

import importlib
import inspect
import subprocess
import sys

import pytest

from docvo.study.registry import PRESETS, run_preset


def test_registry_imports_without_torch():
    code = "import sys, docvo.study.registry, docvo.study.presets.settings; assert 'torch' not in sys.modules, 'torch'"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_has_a_description_and_the_campaign_protocol(name):
    """One-line description; default scenes; a cell function of (settings, scene) and a report of
    (out, settings, cells)."""
    preset = PRESETS[name]
    assert preset.description and "\n" not in preset.description
    module = importlib.import_module(f"docvo.study.presets.{preset.module}")
    assert module.DEFAULT_SCENES and all(isinstance(s, str) for s in module.DEFAULT_SCENES)
    assert len(inspect.signature(module.cell).parameters) == 2
    assert len(inspect.signature(module.report).parameters) == 3


def test_unknown_preset_names_the_choices(tmp_path):
    with pytest.raises(ValueError, match="unknown study preset 'nope'; choose one of basin, lr, masks"):
        run_preset("nope", tmp_path)
