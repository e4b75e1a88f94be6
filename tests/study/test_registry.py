"""The preset registry: torch-free to import, and every named preset runs through a module of
docvo.study.presets with a ``run(out, settings)``."""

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
def test_every_preset_has_a_description_and_a_runner(name):
    preset = PRESETS[name]
    assert preset.description and "\n" not in preset.description
    run = importlib.import_module(f"docvo.study.presets.{preset.module}").run
    assert list(inspect.signature(run).parameters) == ["out", "s"]


def test_unknown_preset_names_the_choices(tmp_path):
    with pytest.raises(ValueError, match="unknown study preset 'nope'; choose one of basin, lr, masks"):
        run_preset("nope", tmp_path)
