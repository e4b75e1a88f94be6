"""The source a module can run: its *static import closure* within docvo and sim, and its digest.

A campaign reuses a stored cell only while the code the cell ran is unchanged
(:mod:`docvo.study.campaign`).  That code is the closure of the preset's ``cell`` module: the module
itself, every module named by any of its import statements (at module level or inside a function,
``TYPE_CHECKING`` blocks included; relative imports resolved; ``from package import name`` counts
``package.name`` when that is a module), every module named by a constant string passed to
``importlib.import_module``, the ``__init__.py`` of every parent package, and so on for each module
found, restricted to the packages :data:`PACKAGES`.  Files are found on disk, never imported, so the
closure of a module is known without running it.  ``tests/study/test_import_closure.py`` runs cells
in a fresh process and checks that every docvo or sim module they import is in the closure of their
``cell`` module.  A plug-in method's own code is found the same way (:func:`plugin_digest`): the
closure of its module over the modules beside it and on ``sys.path`` outside the installed
libraries, so that editing a helper it imports recomputes its cells.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import sys
import sysconfig
from pathlib import Path

#: The packages whose modules a closure follows (third-party code is not hashed).
PACKAGES = ("docvo", "sim")


def package_roots(packages: tuple[str, ...] = PACKAGES) -> dict[str, Path]:
    """``name -> directory`` of each top-level package (found without importing it); a root may
    also be a top-level module's own ``.py`` file (:func:`plugin_roots`)."""
    roots = {}
    for name in packages:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise ValueError(f"package {name!r} is not importable here")
        roots[name] = Path(spec.origin).parent
    return roots


def module_file(name: str, roots: dict[str, Path]) -> Path | None:
    """The source file of module ``name`` under ``roots`` (a package's ``__init__.py``), or None when
    ``name`` is outside them or names no module (e.g. a class imported by ``from m import C``)."""
    top, *rest = name.split(".")
    if top not in roots:
        return None
    if roots[top].suffix == ".py":  # a top-level module file, not a package
        return None if rest else roots[top]
    base = roots[top].joinpath(*rest)
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if rest and base.with_name(base.name + ".py").is_file():
        return base.with_name(base.name + ".py")
    return None


def _is_import_module(func: ast.expr) -> bool:
    return (isinstance(func, ast.Attribute) and func.attr == "import_module") or (isinstance(func, ast.Name) and func.id == "import_module")


def imported_names(source: str | bytes, module: str, is_package: bool) -> set[str]:
    """Every absolute module name that the source of ``module`` imports (module docstring); names
    that turn out to be attributes are filtered by the caller."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                package = module.split(".") if is_package else module.split(".")[:-1]
                package = package[: len(package) - (node.level - 1)]
                base = ".".join(package + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names if alias.name != "*")
        elif (isinstance(node, ast.Call) and _is_import_module(node.func) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            names.add(node.args[0].value)
    return names


def import_closure(module: str, roots: dict[str, Path] | None = None) -> dict[str, Path]:
    """``name -> source file`` of every module in the static import closure of ``module`` (module
    docstring), ``roots`` defaulting to :func:`package_roots`; ``ValueError`` if ``module`` is not
    under them."""
    roots = package_roots() if roots is None else roots
    if module_file(module, roots) is None:
        raise ValueError(f"module {module!r} is not a module of {', '.join(roots)}")
    found: dict[str, Path] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        if name in found or (file := module_file(name, roots)) is None:
            continue
        found[name] = file
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]
        todo += imported_names(file.read_bytes(), name, file.name == "__init__.py")
    return dict(sorted(found.items()))


def closure_digest(module: str, roots: dict[str, Path] | None = None) -> str:
    """A hash of the files of :func:`import_closure` of ``module``, by module name and content."""
    h = hashlib.sha256()
    for name, file in import_closure(module, roots).items():
        h.update(name.encode() + b"\0" + file.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def plugin_roots(file: Path, module: str) -> dict[str, Path]:
    """The roots a plug-in method's own modules are found in: every top-level module (``name.py``)
    and package (``name/__init__.py``) beside the plug-in ``file`` of module ``module`` (beside its
    top package for a dotted name) and in the ``sys.path`` entries outside the installed libraries,
    first found first, less docvo and sim (the campaign's code digest covers those)."""
    file = file.resolve()
    depth = module.count(".") + (file.name == "__init__.py")
    library = {Path(sysconfig.get_paths()[k]).resolve() for k in ("stdlib", "platstdlib", "purelib", "platlib")}
    search = [file.parents[depth]] + [Path(e or ".").resolve() for e in sys.path]
    roots: dict[str, Path] = {module.split(".")[0]: file if depth == 0 else file.parents[depth - 1]}
    for d in search:
        if not d.is_dir() or any(d == lib or lib in d.parents for lib in library):
            continue
        for entry in sorted(d.iterdir()):
            name = entry.stem if entry.suffix == ".py" else entry.name
            if name in roots or name in PACKAGES or not name.isidentifier():
                continue
            if entry.suffix == ".py" and entry.is_file():
                roots[name] = entry
            elif (entry / "__init__.py").is_file():
                roots[name] = entry
    return roots


def plugin_digest(file: Path, module: str) -> str:
    """:func:`closure_digest` of a plug-in method's module ``module`` in ``file`` over
    :func:`plugin_roots`: the plug-in and the helper modules it imports, so that a campaign
    recomputes its cells when any of them changes."""
    return closure_digest(module, plugin_roots(file, module))
