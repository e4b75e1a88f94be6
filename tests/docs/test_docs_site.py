"""The documentation site (mkdocs.yml, docs/): every page of the navigation exists, the API pages
name every public module of their layer and each of those imports, every lesson is on the lessons
page, and the site builds with no warning (``mkdocs build --strict``: broken links and anchors, and
docstrings griffe cannot read, are warnings)."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import yaml

from docvo.layers import LAYERS

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
API = DOCS / "api"
#: Layers documented by their command line (``docvo --help``) rather than an API page.
NO_API_PAGE = {"cli"}


def _nav_files(nav) -> list[str]:
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, list):
        return [f for item in nav for f in _nav_files(item)]
    return [f for value in nav.values() for f in _nav_files(value)]


def _config() -> dict:
    return yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))


def _documented(page: Path) -> list[str]:
    """The modules a page renders with mkdocstrings (``::: docvo.x``)."""
    return re.findall(r"^::: ([\w.]+)\s*$", page.read_text(encoding="utf-8"), re.M)


def _public_modules(layer: str) -> list[str]:
    """Every module of a layer whose path has no private part (``_x``), the test modules of the
    packaged suites left out, the layer's package first."""
    found = []
    for file in sorted((ROOT / "docvo" / layer).rglob("*.py")):
        parts = list(file.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts) or parts[-1].startswith("test_"):
            continue
        found.append(".".join(parts))
    return found


def test_every_page_of_the_navigation_exists():
    config = _config()
    missing = [f for f in _nav_files(config["nav"]) if not (ROOT / config.get("docs_dir", "docs") / f).is_file()]
    assert not missing, missing


def test_the_api_pages_cover_every_public_module_of_their_layer():
    pages = {p.stem for p in API.glob("*.md")} - {"index"}
    assert pages == set(LAYERS) - NO_API_PAGE
    for layer in pages:
        documented = _documented(API / f"{layer}.md")
        assert sorted(documented) == sorted(_public_modules(layer)), layer
    nav = _nav_files(_config()["nav"])
    assert all(f"api/{layer}.md" in nav for layer in pages)


def test_every_module_of_the_api_pages_imports():
    modules = [m for page in sorted(API.glob("*.md")) for m in _documented(page)]
    assert "docvo" in modules and "docvo.geometry.so3" in modules
    failed = {}
    for module in modules:
        try:
            importlib.import_module(module)
        except Exception as e:  # noqa: BLE001 - every failure is reported with its module
            failed[module] = f"{type(e).__name__}: {e}"
    assert not failed, failed


def test_the_lessons_page_names_every_lesson():
    text = (DOCS / "lessons.md").read_text(encoding="utf-8")
    lessons = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "notebooks").glob("[0-9][0-9]_*.py"))
    assert lessons and [l for l in lessons if f"`{l}`" not in text] == []


def test_the_site_builds_without_a_warning(tmp_path):
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-4000:]
    assert "WARNING" not in done.stderr, done.stderr[-4000:]
    reference = (tmp_path / "site" / "api" / "geometry" / "index.html").read_text(encoding="utf-8")
    assert 'id="docvo.geometry.so3.so3_exp"' in reference, "the API pages are rendered from the docstrings"
