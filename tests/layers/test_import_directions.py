"""The layering rules of docs/CONVENTIONS.md ("Layers"), checked on the source of every module.

Read with ``ast`` (no checked module is imported), so a violation anywhere fails here even if no
test imports the module. Imports under ``if TYPE_CHECKING:`` are checked like any other: an annotation is a
dependency of the design. The rule itself is :mod:`docvo.layers`; the texts that state it (the
CONVENTIONS table, :mod:`docvo`'s docstring) are checked against it too.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from docvo.layers import LAYERS, TOP_LEVEL_MODULES

ROOT = Path(__file__).resolve().parents[2]

#: What each layer or top-level module of docvo may import from docvo (its own layer is always allowed).
ALLOWED: dict[str, set[str]] = {
    **{layer: {*deps, *(m for m, users in TOP_LEVEL_MODULES.items() if layer in users)} for layer, deps in LAYERS.items()},
    **{module: set() for module in TOP_LEVEL_MODULES},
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
    """``(line, absolute module name)`` of every import, those under ``if TYPE_CHECKING:`` included."""
    out = []
    for node in ast.walk(tree):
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


def _module_violations(rel: str, module: str, tree: ast.Module, is_package: bool) -> list[str]:
    """What module ``module`` (source file ``rel``, parsed as ``tree``) does against the rules."""
    found = []
    layer = _layer(module)
    if layer is None:  # docvo/__init__.py: the public API is resolved lazily, by name
        for lineno, name in _imports(tree, module, True):
            if name.startswith("docvo."):
                found.append(f"{rel}:{lineno}: docvo/__init__.py must not import {name} (the API is lazy)")
        return found
    if layer not in ALLOWED:
        return [f"{rel}: layer {layer!r} is not in docvo.layers"]
    # docvo/cli/__init__.py is the entry point (``docvo.cli:main``): nothing imports it.
    if is_package and module.count(".") == 1 and layer != "cli":
        body = [n for n in tree.body if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))]
        if any(isinstance(n, (ast.Import, ast.ImportFrom)) for n in body):
            found.append(f"{rel}: a layer's __init__.py imports nothing (the CLI must start without torch)")
    for lineno, name in _imports(tree, module, is_package):
        top = name.split(".")[0]
        target = _layer(name)
        if target is not None and target != layer and target in ALLOWED and target not in ALLOWED[layer]:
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


def _violations_docvo() -> list[str]:
    found = []
    for path in _modules("docvo"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += _module_violations(str(path.relative_to(ROOT)), _dotted(path), tree, path.name == "__init__.py")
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


def test_an_annotation_import_against_the_order_is_a_violation() -> None:
    """An import under ``if TYPE_CHECKING:`` is checked like any other: viz annotating with a vo type
    (vo imports viz) is reported, and the same annotation from a lower layer is not."""
    source = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n"
        "    from docvo.vo.pipeline import RunResult\n"
        "    from docvo.geometry.point_cloud import PointCloud\n"
    )
    found = _module_violations("docvo/viz/run_plots.py", "docvo.viz.run_plots", ast.parse(source), False)
    assert found and all(f.startswith("docvo/viz/run_plots.py:3: layer 'viz' must not import docvo.vo.pipeline") for f in found)


#: docvo's own docstring: the lines ``    name/   what it holds`` list the layers.
DOCSTRING_LAYER = re.compile(r"^    ([a-z_]+)/ ", re.MULTILINE)


def _docstring_layers(docstring: str) -> list[str]:
    return DOCSTRING_LAYER.findall(docstring)


def _conventions_table(markdown: str) -> list[tuple[str, set[str]]]:
    """``(layer, the backticked names of its second column)`` per row of the table under "## Layers"."""
    section = markdown.split("\n## Layers\n", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        m = re.match(r"\| `docvo/([a-z_]+)/` \|([^|]*)\|", line)
        if m:
            rows.append((m.group(1), set(re.findall(r"`([^`]+)`", m.group(2)))))
    return rows


def _disagreements(docstring_layers: list[str], table: list[tuple[str, set[str]]]) -> list[str]:
    """Where the docstring's list and the CONVENTIONS table differ from :mod:`docvo.layers`."""
    found = []
    if docstring_layers != list(LAYERS):
        found.append(f"docvo/__init__.py lists the layers as {docstring_layers}, docvo.layers as {list(LAYERS)}")
    if [layer for layer, _ in table] != list(LAYERS):
        found.append(f"docs/CONVENTIONS.md's table lists {[layer for layer, _ in table]}, docvo.layers {list(LAYERS)}")
    for layer, names in table:
        expected = ALLOWED.get(layer, set()) - {"errors"}  # every layer's: the table's header says so
        if names != expected:
            found.append(f"docs/CONVENTIONS.md: {layer} may import {sorted(names)}, docvo.layers says {sorted(expected)}")
    return found


def test_the_order_is_true_and_covers_every_module() -> None:
    """Each layer imports only layers before it in docvo.layers (so the list is an order), every
    folder of docvo is a layer and every top-level module is in the table."""
    for i, (layer, deps) in enumerate(LAYERS.items()):
        assert set(deps) <= set(list(LAYERS)[:i]), f"{layer} may import a layer listed after it: {deps}"
    assert {p.name for p in (ROOT / "docvo").iterdir() if (p / "__init__.py").is_file()} == set(LAYERS)
    assert {p.stem for p in (ROOT / "docvo").glob("*.py")} - {"__init__"} == set(TOP_LEVEL_MODULES)


def test_the_docs_state_the_order_of_docvo_layers() -> None:
    """docvo's docstring lists the layers in docvo.layers' order; the CONVENTIONS table has one row
    per layer in that order, naming exactly what docvo.layers lets it import."""
    docstring = ast.get_docstring(ast.parse((ROOT / "docvo" / "__init__.py").read_text(encoding="utf-8"))) or ""
    table = _conventions_table((ROOT / "docs" / "CONVENTIONS.md").read_text(encoding="utf-8"))
    found = _disagreements(_docstring_layers(docstring), table)
    assert not found, "\n".join(found)


def test_the_docs_check_sees_a_disagreement() -> None:
    """Two layers swapped in the docstring, a missing row and a name too many are each reported."""
    order = list(LAYERS)
    table = [(layer, ALLOWED[layer] - {"errors"}) for layer in order]
    assert _disagreements(order, table) == []
    swapped = order[:]
    swapped[5], swapped[7] = swapped[7], swapped[5]
    assert len(_disagreements(swapped, table)) == 1
    assert len(_disagreements(order, table[:-1])) == 1
    assert len(_disagreements(order, [(table[0][0], {"vo"}), *table[1:]])) == 1
