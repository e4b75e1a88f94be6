"""The examples in the docstrings of docvo/geometry and of the public API (the modules named in
``docvo._API``) run, one test per docstring, so ``make test`` runs them.

They run here, through :mod:`doctest`, rather than through pytest's ``--doctest-modules``: that
option collects every ``conftest.py`` as a module too, and with the suite's several ``conftest.py``
(no ``__init__.py``, pytest's default import mode) a run over some test folders fails to collect
("import file mismatch").  The modules are found from ``docvo._API`` and the geometry package, so a
new public module's examples run without a list to keep."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil

import pytest

import docvo
import docvo.geometry

GEOMETRY = sorted(f"docvo.geometry.{m.name}" for m in pkgutil.iter_modules(docvo.geometry.__path__))
MODULES = sorted(set(docvo._API.values()) | set(GEOMETRY))
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _examples() -> list[doctest.DocTest]:
    finder = doctest.DocTestFinder()
    tests = [t for name in MODULES for t in finder.find(importlib.import_module(name), name) if t.examples]
    return sorted(tests, key=lambda t: t.name)


EXAMPLES = _examples()


@pytest.mark.parametrize("example", EXAMPLES, ids=[t.name for t in EXAMPLES])
def test_docstring_examples_run(example: doctest.DocTest) -> None:
    """Every example of the docstring gives the output it shows."""
    report: list[str] = []
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    example.globs = dict(example.globs)  # each docstring starts from its module's names alone
    result = runner.run(example, out=report.append, clear_globs=True)
    assert result.failed == 0, "".join(report)


def test_every_public_geometry_function_has_an_example() -> None:
    """Each public function of docvo/geometry's torch modules (so3, se3, camera, warp) shows a
    runnable example in its docstring, and they are among the examples run here."""
    missing = []
    for name in ("so3", "se3", "camera", "warp"):
        module = importlib.import_module(f"docvo.geometry.{name}")
        for fname, fn in inspect.getmembers(module, inspect.isfunction):
            if fn.__module__ == module.__name__ and not fname.startswith("_") and ">>>" not in (fn.__doc__ or ""):
                missing.append(f"{module.__name__}.{fname}")
    assert not missing, missing
    assert {"docvo.geometry.se3.pose_exp", "docvo.geometry.warp.inverse_warp"} <= {t.name for t in EXAMPLES}


def test_a_wrong_example_fails() -> None:
    """The runner reports an example whose output differs from the one shown (so a stale example
    cannot pass)."""
    stale = doctest.DocTestParser().get_doctest(">>> 1 + 1\n3\n", {}, "stale", None, 0)
    report: list[str] = []
    assert doctest.DocTestRunner(optionflags=FLAGS).run(stale, out=report.append).failed == 1
    assert "Expected:\n    3\nGot:\n    2" in "".join(report)
