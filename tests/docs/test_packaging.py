"""What an install gets: the metadata (an SPDX license string, the LICENSE file, a citation), and a
wheel, built from the checkout's files, that holds the license and the shipped networks and whose
``help(docvo)`` works with the runtime dependencies alone (docs/CONVENTIONS.md, "Layers": the
public API is resolved lazily, so ``help`` imports every public module, ``docvo.testing``'s too)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from importlib import metadata, resources
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: The shipped networks, as package data of docvo.networks (``make checkpoint`` writes them).
SHIPPED = ("networks.pt", "config.json", "history.json")
SHIPPED_DIR = "docvo/networks/shipped/tiny_street"

pytestmark = pytest.mark.xdist_group("packaging_wheel")


def test_the_license_is_an_spdx_string_with_its_file():
    project = PYPROJECT["project"]
    assert project["license"] == "MIT", "an SPDX expression; the TOML-table form is deprecated (PEP 639)"
    assert project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text


def test_the_metadata_names_authors_and_project_urls():
    project = PYPROJECT["project"]
    assert project["authors"] and all(a.get("name") for a in project["authors"])
    assert set(project["urls"]) == {"Homepage", "Documentation", "Source", "Issues"}
    assert all(re.match(r"https://\S+$", url) for url in project["urls"].values())
    assert not any(c.startswith("License ::") for c in project["classifiers"]), "PEP 639 forbids them beside an SPDX license"


def test_hypothesis_is_a_runtime_dependency():
    """``docvo.testing`` (strategies, ``docvo.rendered_pairs``) imports it, and ``help(docvo)`` with it."""
    names = [re.match(r"[A-Za-z0-9_.-]+", d).group(0).lower() for d in PYPROJECT["project"]["dependencies"]]
    assert "hypothesis" in names


def test_citation_cff_cites_the_software_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    for key in ("cff-version", "message", "title", "authors", "type", "license", "version"):
        assert cff.get(key), key
    assert cff["type"] == "software" and cff["license"] == PYPROJECT["project"]["license"]
    assert str(cff["version"]) == PYPROJECT["project"]["version"]
    paper = cff["preferred-citation"]
    assert paper["title"] == "Deep Online Correction for Monocular Visual Odometry"
    assert paper["year"] == 2021 and "ICRA" in paper["collection-title"]
    assert [a["family-names"] for a in paper["authors"]] == ["Zhang", "Sui", "Wang", "Meng", "Zhu", "Zhang"]


def test_the_shipped_networks_are_package_resources():
    """Found through importlib.resources, wherever docvo is installed (here: the checkout)."""
    base = resources.files("docvo.networks") / "shipped" / "tiny_street"
    for name in SHIPPED:
        assert (base / name).is_file(), name


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from the checkout's files (tracked and new, not ignored), copied first so that the
    build writes nothing into the checkout; the build backend is the environment's own (offline)."""
    src, out = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("wheel")
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for rel in filter(None, files.decode().split("\0")):
        if (ROOT / rel).is_file() and not (ROOT / rel).is_symlink():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, src / rel)
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out), str(src)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return next(out.glob("docvo-*.whl"))


def test_the_wheel_holds_the_license_and_the_shipped_networks(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert any(re.fullmatch(r"docvo-[^/]+\.dist-info/licenses/LICENSE", n) for n in names), names
    for name in SHIPPED:
        packed = zipfile.ZipFile(wheel).read(f"{SHIPPED_DIR}/{name}")
        assert packed == (ROOT / SHIPPED_DIR / name).read_bytes(), name
    meta = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: MIT" in meta and "Requires-Dist: hypothesis" in meta


def _runtime_distributions() -> set[str]:
    """The installed distributions the runtime dependencies need, transitively (extras left out)."""
    def norm(name: str) -> str:
        return re.sub(r"[-_.]+", "-", name).lower()

    todo = [re.match(r"[A-Za-z0-9_.-]+", d).group(0) for d in PYPROJECT["project"]["dependencies"]]
    found: set[str] = set()
    while todo:
        name = norm(todo.pop())
        if name in found:
            continue
        found.add(name)
        try:
            requires = metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        todo += [re.match(r"[A-Za-z0-9_.-]+", r).group(0) for r in requires if "extra ==" not in r]
    return found


#: What every venv has beside the runtime dependencies.
VENV_BASE = ("pip", "setuptools", "pkg_resources", "wheel")

#: Run before ``help(docvo)``: every module of a distribution outside the runtime's is unimportable.
BLOCKER = """
import sys
blocked = set(sys.argv[1].split(","))
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in blocked:
            raise ModuleNotFoundError(f"No module named {name.split('.')[0]!r}")
sys.meta_path.insert(0, Block())
import docvo
assert docvo.__file__.startswith(sys.argv[2]), docvo.__file__
help(docvo)
"""


def test_help_works_from_the_wheel_with_the_runtime_dependencies_alone(wheel, tmp_path):
    """From an empty folder, with docvo from the wheel (not the checkout) and every module that only
    an extra brings (pytest, evo, kornia, ...) unimportable, ``help(docvo)`` prints the whole API."""
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-compile", "--target", str(site), str(wheel)], check=True, timeout=300)
    runtime = {re.sub(r"[-_.]+", "-", n).lower() for n in _runtime_distributions()}
    blocked = sorted(module for module, dists in metadata.packages_distributions().items()
                     if not module.startswith("_") or module == "_pytest"
                     if not any(re.sub(r"[-_.]+", "-", d).lower() in runtime for d in dists) and module not in sys.stdlib_module_names
                     and module not in ("docvo", "sim", *VENV_BASE))
    assert "pytest" in blocked
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site), "PAGER": "cat"}
    done = subprocess.run([sys.executable, "-c", BLOCKER, ",".join(blocked), str(site)], cwd=empty, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "No module named" not in done.stdout, done.stdout[-2000:]
    assert "rendered_pairs" in done.stdout and len(done.stdout.splitlines()) > 1000
