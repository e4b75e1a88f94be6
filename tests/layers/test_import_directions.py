"""The layering rules of docs/CONVENTIONS.md ("Layers"), checked on the source of every module.

Read with ``ast`` (nothing is imported), so a violation anywhere fails here even if no test imports
the module. Imports under ``if TYPE_CHECKING:`` are annotations only and are not dependencies.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: What each layer of docvo may import from docvo (its own layer is always allowed).
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "threads": set(),
    "memory": set(),
    "geometry": {"errors"},
    "correction": {"geometry", "errors"},
    "metrics": {"geometry", "errors"},
    "synthetic": {"geometry", "errors"},
    "networks": {"geometry", "data", "errors"},
    "data": {"geometry", "metrics", "errors"},
    "viz": {"geometry", "metrics", "data", "errors"},
    "vo": {"geometry", "correction", "metrics", "synthetic", "networks", "data", "viz", "errors", "threads", "memory"},
    "training": {"geometry", "correction", "metrics", "synthetic", "networks", "data", "errors", "threads", "memory"},
    "study": {"geometry", "correction", "metrics", "synthetic", "networks", "data", "viz", "vo", "errors", "threads", "memory"},
    "testing": {"geometry", "correction", "metrics", "synthetic", "networks", "data", "viz", "vo", "study", "training", "errors", "threads", "memory"},
    "cli": {"geometry", "correction", "metrics", "synthetic", "networks", "data", "viz", "vo", "study", "training", "testing", "errors", "threads", "memory"},
}
CORE = {"geometry", "correction", "metrics"}
#: Third-party packages of files, images and plots that the numerical core must not import.
CORE_FORBIDDEN = {"sim", "cv2", "matplotlib", "pyrender", "OpenGL", "trimesh", "yaml", "PIL"}
#: The layers that may join docvo and the renderer.
MAY_IMPORT_SIM = {"study", "testing", "cli"}
#: Calls that read or write files; the core does none.
IO_CALLS = {"open", "read_text", "write_text", "read_bytes", "write_bytes", "save", "load", "savetxt", "loadtxt", "imread", "imwrite"}


def _modules(package: str) -> list[Path]:
    return sorted(p for p in (ROOT / package).rglob("*.py") if "__pycache__" not in p.parts)


def _dotted(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(tree: ast.Module, module: str, is_package: bool) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import outside ``if TYPE_CHECKING:`` blocks."""
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, name))
            # ``from docvo import x`` / ``from docvo.vo import pipeline`` import submodules too
            out += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return out


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "docvo" and len(parts) > 1 else None


def _violations_docvo() -> list[str]:
    found = []
    known = set(ALLOWED)
    for path in _modules("docvo"):
        module = _dotted(path)
        rel = path.relative_to(ROOT)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        layer = _layer(module)
        if layer is None:  # docvo/__init__.py: the public API is resolved lazily, by name
            for lineno, name in _imports(tree, module, True):
                if name.startswith("docvo."):
                    found.append(f"{rel}:{lineno}: docvo/__init__.py must not import {name} (the API is lazy)")
            continue
        if layer not in known:
            found.append(f"{rel}: layer {layer!r} is not in the rules of this test")
            continue
        # docvo/cli/__init__.py is the entry point (``docvo.cli:main``): nothing imports it.
        if path.name == "__init__.py" and module.count(".") == 1 and layer != "cli":
            body = [n for n in tree.body if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))]
            if any(isinstance(n, (ast.Import, ast.ImportFrom)) for n in body):
                found.append(f"{rel}: a layer's __init__.py imports nothing (the CLI must start without torch)")
        for lineno, name in _imports(tree, module, path.name == "__init__.py"):
            top = name.split(".")[0]
            target = _layer(name)
            if target is not None and target != layer and target in known and target not in ALLOWED[layer]:
                found.append(f"{rel}:{lineno}: layer {layer!r} must not import {name}")
            if top == "sim" and layer not in MAY_IMPORT_SIM:
                found.append(f"{rel}:{lineno}: layer {layer!r} must not import the renderer ({name})")
            if layer in CORE and top in CORE_FORBIDDEN:
                found.append(f"{rel}:{lineno}: the core ({layer}) must not import {name}")
        if layer in CORE:
            for node in ast.walk(tree):
                if isinstance(node, ast.Call):
                    f = node.func
                    name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
                    if name in IO_CALLS:
                        found.append(f"{rel}:{node.lineno}: the core ({layer}) does no file I/O ({name}(...))")
    return found


def _violations_sim() -> list[str]:
    found = []
    for path in _modules("sim"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for lineno, name in _imports(tree, _dotted(path), path.name == "__init__.py"):
            if name.split(".")[0] == "docvo":
                found.append(f"{path.relative_to(ROOT)}:{lineno}: sim must never import docvo ({name})")
    return found


def _violations_tests() -> list[str]:
    """Tests import no private name of another module and no other test module."""
    test_modules = {p.stem for p in _modules("tests")}
    found = []
    for path in _modules("tests"):
        rel = path.relative_to(ROOT)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                top = node.module.split(".")[0]
                if top in ("docvo", "sim"):
                    for a in node.names:
                        if a.name.startswith("_"):
                            found.append(f"{rel}:{node.lineno}: imports the private name {node.module}.{a.name}")
                if top in test_modules or top == "tests":
                    found.append(f"{rel}:{node.lineno}: imports the test module {node.module}")
            elif isinstance(node, ast.ImportFrom) and node.level:
                found.append(f"{rel}:{node.lineno}: relative import of a test module")
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.split(".")[0] in test_modules or a.name.split(".")[0] == "tests":
                        found.append(f"{rel}:{node.lineno}: imports the test module {a.name}")
    return found


@pytest.mark.parametrize("check", [_violations_docvo, _violations_sim, _violations_tests], ids=["docvo", "sim", "tests"])
def test_import_directions_hold_for_every_module(check) -> None:
    """Every module obeys the layer table; each violation is listed with its file and line."""
    found = check()
    assert not found, "\n".join(found)


def test_the_checker_sees_a_violation(tmp_path: Path) -> None:
    """The checker is not vacuous: an import against the rules, in code it parses, is reported."""
    tree = ast.parse("from docvo.cli import main\nimport sim.render\n")
    names = [n for _, n in _imports(tree, "docvo.geometry.so3", False)]
    assert "docvo.cli" in names and "sim.render" in names
    assert "cli" not in ALLOWED["geometry"] and "geometry" not in MAY_IMPORT_SIM
    tree = ast.parse("from .so3 import so3_exp\n")
    assert [n for _, n in _imports(tree, "docvo.geometry.se3", False)][0] == "docvo.geometry.so3"
