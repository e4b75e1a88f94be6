"""Method names and import paths -> method objects (:mod:`docvo.correction.method_interface`).

A *method spec* is one of

* a built-in name: ``doc``, ``doc+``, ``gauss-newton``, ``levenberg-marquardt`` (DOC with that
  optimiser), ``doc+gauss-newton``; built with the caller's :class:`~docvo.correction.config.DOCConfig`;
* a name given to :func:`register_method` in this process;
* an import path ``package.module:Name`` or ``path/to/file.py:Name``, ``Name`` being a method
  object, or a class or function that returns one when called with no arguments.

Import paths let a method run anywhere docvo runs, Dask workers included (they import it
themselves): ``docvo study --preset basin --method examples/lbfgs_alignment.py:LBFGSAlignment``.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

from docvo.correction.config import DOCConfig
from docvo.correction.doc_methods import DOCMethod, DOCPlusMethod
from docvo.correction.method_interface import MethodError, PoseCorrectionMethod, check_method

Factory = Callable[[DOCConfig], PoseCorrectionMethod]

BUILTIN: dict[str, Factory] = {
    "doc": lambda c: DOCMethod(c),
    "doc+": lambda c: DOCPlusMethod(c),
    "gauss-newton": lambda c: DOCMethod(replace(c, optimizer="gauss-newton"), name="gauss-newton"),
    "levenberg-marquardt": lambda c: DOCMethod(replace(c, optimizer="levenberg-marquardt"), name="levenberg-marquardt"),
    "doc+gauss-newton": lambda c: DOCPlusMethod(replace(c, optimizer="gauss-newton"), name="doc+gauss-newton"),
}
_REGISTERED: dict[str, Factory] = {}
#: Module key -> sha256 of the file's source when it was imported (file-path methods).
_LOADED_DIGEST: dict[str, str] = {}


def register_method(name: str, factory: Factory) -> None:
    """Make ``name`` a method spec in this process: ``factory(config)`` returns the method.
    (Workers of a distributed study do not see it: give them an import path instead.)"""
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"a method name must be a non-empty string without ':', got {name!r}")
    if name in BUILTIN:
        raise ValueError(f"{name!r} is a built-in method; choose another name")
    _REGISTERED[name] = factory


def list_methods() -> list[str]:
    """Built-in and registered names."""
    return [*BUILTIN, *_REGISTERED]


def is_import_path(spec: str) -> bool:
    return ":" in spec


def _module_of(path: str, spec: str) -> Any:
    if path.endswith(".py"):
        file = Path(path).expanduser().resolve()
        if not file.is_file():
            raise MethodError(f"method {spec!r}: no file {file}")
        key = "docvo_method_" + hashlib.sha256(str(file).encode()).hexdigest()[:16]
        # an edited file is imported afresh (a notebook or a long session edits its method)
        digest = hashlib.sha256(file.read_bytes()).hexdigest()
        if key not in sys.modules or _LOADED_DIGEST.get(key) != digest:
            loader_spec = importlib.util.spec_from_file_location(key, file)
            module = importlib.util.module_from_spec(loader_spec)  # type: ignore[arg-type]
            sys.modules[key] = module
            try:
                loader_spec.loader.exec_module(module)  # type: ignore[union-attr]
            except (Exception, SystemExit) as e:  # a plug-in's sys.exit is its error, not docvo's exit
                del sys.modules[key]
                raise MethodError(f"method {spec!r}: importing {file} failed: {type(e).__name__}: {e}") from e
            _LOADED_DIGEST[key] = digest
        return sys.modules[key]
    try:
        return importlib.import_module(path)
    except (Exception, SystemExit) as e:
        raise MethodError(f"method {spec!r}: cannot import module {path!r} ({type(e).__name__}: {e}); "
                          f"is it on the Python path (PYTHONPATH) of every process that runs it?") from e


def source_file(spec: str) -> Path | None:
    """The file that defines an import-path method (None for a built-in or registered name)."""
    if not is_import_path(spec):
        return None
    module = _module_of(spec.rsplit(":", 1)[0], spec)
    f = getattr(module, "__file__", None)
    return Path(f) if f else None


def make_method(spec: str, config: DOCConfig = DOCConfig()) -> PoseCorrectionMethod:
    """The method ``spec`` names (module docstring); built-ins and registered names get ``config``.

    Raises:
        ValueError: an unknown name (the message lists the built-in ones and the import-path forms).
        MethodError: the import fails, the module lacks ``Name``, or the object is no method.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"a method spec must be a non-empty string, got {spec!r}")
    if spec in BUILTIN:
        return BUILTIN[spec](config)
    if spec in _REGISTERED:
        return check_method(_REGISTERED[spec](config), f" (registered as {spec!r})")
    if not is_import_path(spec):
        raise ValueError(f"unknown method {spec!r}: not one of {', '.join(list_methods())}, nor an import path "
                         f"'package.module:Name' or 'path/to/file.py:Name'")
    path, attr = spec.rsplit(":", 1)
    module = _module_of(path, spec)
    if not hasattr(module, attr):
        names = sorted(n for n in vars(module) if not n.startswith("_"))
        raise MethodError(f"method {spec!r}: module {path!r} has no {attr!r} (it has {', '.join(names) or 'nothing public'})")
    obj = getattr(module, attr)
    if isinstance(obj, type) or (callable(obj) and not isinstance(getattr(obj, "kind", None), str)):
        try:
            obj = obj()
        except (Exception, SystemExit) as e:
            raise MethodError(f"method {spec!r}: calling {attr}() failed: {type(e).__name__}: {e}") from e
    return check_method(obj, f" ({spec})")
