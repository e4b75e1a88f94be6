"""The doctests ``make test`` runs: pytest's ``--doctest-modules`` over the ``testpaths`` of
pyproject.toml, which must cover every public-API module (``docvo._API``) that has examples, and
docvo/geometry, whose public functions each show one."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import tomllib
from pathlib import Path

import docvo
import docvo.geometry

ROOT = Path(__file__).resolve().parents[2]
PYTEST = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]


def _has_examples(module_name: str) -> bool:
    module = importlib.import_module(module_name)
    return any(test.examples for test in doctest.DocTestFinder().find(module, module_name))


def _under_testpaths(module_name: str) -> bool:
    path = Path(importlib.import_module(module_name).__file__).resolve()
    return any(path.is_relative_to(ROOT / p) for p in PYTEST["testpaths"])


def _geometry_modules() -> list[str]:
    return [f"docvo.geometry.{m.name}" for m in pkgutil.iter_modules(docvo.geometry.__path__)]


def test_make_test_collects_doctests():
    """``--doctest-modules`` is among pytest's default options, so ``make test`` runs the examples."""
    assert "--doctest-modules" in PYTEST["addopts"].split()


def test_every_public_module_with_examples_is_run():
    """A module of the public API (or of docvo/geometry) whose docstrings hold examples lies under a
    testpath, so its examples cannot go stale unrun; tests/ stays the first testpath."""
    assert PYTEST["testpaths"][0] == "tests"
    modules = sorted(set(docvo._API.values()) | set(_geometry_modules()))
    unrun = [m for m in modules if _has_examples(m) and not _under_testpaths(m)]
    assert not unrun, f"add these to [tool.pytest.ini_options] testpaths in pyproject.toml: {unrun}"


def test_every_public_geometry_function_has_an_example():
    """Each public function of docvo/geometry's torch modules (so3, se3, camera, warp) shows a
    runnable example in its docstring."""
    missing = []
    for name in ("so3", "se3", "camera", "warp"):
        module = importlib.import_module(f"docvo.geometry.{name}")
        for fname, fn in inspect.getmembers(module, inspect.isfunction):
            if fn.__module__ == module.__name__ and not fname.startswith("_") and ">>>" not in (fn.__doc__ or ""):
                missing.append(f"{module.__name__}.{fname}")
    assert not missing, missing
