"""Method specs -> method objects (docvo.vo.method_registry): built-in names with the caller's
config, names registered in this process, and import paths (``module:Name``, ``file.py:Name``)
that resolve, say what is wrong when they do not, and follow an edited file. (Methods run through
studies: tests/study/test_trials.py.)"""

from __future__ import annotations

import textwrap

import pytest

from docvo.correction.config import DOCConfig
from docvo.correction.method_interface import MethodError, MethodResult
from docvo.vo.method_registry import list_methods, make_method, register_method, source_file


class Oracle:
    """A pair method that returns its start (all the registry needs of a method)."""

    name, kind = "oracle", "pair"

    def __call__(self, p):
        return MethodResult(T=p.T_init)


def test_registry_builtins_and_registration():
    """Built-in names carry the caller's config (and their optimiser); a registered name resolves;
    a built-in cannot be re-registered; an unknown name lists the import-path forms."""
    assert {"doc", "doc+", "gauss-newton", "levenberg-marquardt"} <= set(list_methods())
    gn = make_method("gauss-newton", DOCConfig(iterations=4))
    assert gn.kind == "pair" and gn.config.optimizer == "gauss-newton" and gn.config.iterations == 4
    register_method("test-oracle", lambda config: Oracle())
    assert make_method("test-oracle").name == "oracle"
    with pytest.raises(ValueError, match="built-in"):
        register_method("doc", lambda c: Oracle())
    with pytest.raises(ValueError, match="unknown method 'nope'.*import path"):
        make_method("nope")


def test_import_paths(tmp_path, monkeypatch):
    """``file.py:Name`` and ``module:Name`` resolve (a class is instantiated); a missing file,
    module, attribute or a non-method say which."""
    f = tmp_path / "my_method.py"
    f.write_text(textwrap.dedent('''
        from docvo.correction.method_interface import MethodResult
        class Mine:
            name, kind = "mine", "pair"
            def __call__(self, p):
                return MethodResult(T=p.T_init)
        not_a_method = 3
    '''))
    assert make_method(f"{f}:Mine").name == "mine"
    monkeypatch.syspath_prepend(str(tmp_path))
    assert make_method("my_method:Mine").name == "mine"
    assert source_file(f"{f}:Mine") == f.resolve() and source_file("my_method:Mine") == f and source_file("doc") is None
    with pytest.raises(MethodError, match="no file"):
        make_method(f"{tmp_path}/missing.py:Mine")
    with pytest.raises(MethodError, match="cannot import module 'no_such_module_xyz'"):
        make_method("no_such_module_xyz:Mine")
    with pytest.raises(MethodError, match="has no 'Other'.*Mine"):
        make_method(f"{f}:Other")
    with pytest.raises(MethodError, match="not a pose-correction method"):
        make_method(f"{f}:not_a_method")


def test_an_edited_method_file_is_imported_afresh(tmp_path):
    """A file-path method reflects the file as it is now (a notebook edits its method and resolves it
    again): an added class resolves and a changed one runs its new code."""
    f = tmp_path / "edited.py"
    body = 'from docvo.correction.method_interface import MethodResult\nclass A:\n    name, kind = "{}", "pair"\n' \
           '    def __call__(self, p):\n        return MethodResult(T=p.T_init)\n'
    f.write_text(body.format("first"))
    assert make_method(f"{f}:A").name == "first"
    f.write_text(body.format("second") + body.replace("class A", "class B").format("b"))
    assert make_method(f"{f}:A").name == "second" and make_method(f"{f}:B").name == "b"
