"""The static import closure of a module (docvo.study.import_closure): what it follows (every import
statement, function-level and relative ones, constant strings given to ``importlib.import_module``,
parent packages), what it leaves out (third-party code, names that are no modules), its digest's
response to edits, and, run for real, that a cell imports no docvo or sim module outside the
closure of its preset's ``cell`` module."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from docvo.study.import_closure import closure_digest, import_closure, package_roots
from docvo.study.registry import PRESETS


def tree(root, files):
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_the_closure_follows_every_kind_of_import_and_only_modules(tmp_path):
    root = tree(tmp_path / "pkg", {
        "__init__.py": "",
        "a/__init__.py": "",
        "a/top.py": "import numpy\nfrom . import near\nfrom .near import CONSTANT\nfrom ..b.far import thing\n"
                    "def f():\n    from pkg.c import late\n    import importlib\n    return importlib.import_module('pkg.d')\n",
        "a/near.py": "CONSTANT = 1\n",
        "b/__init__.py": "",
        "b/far.py": "thing = 2\n",
        "c.py": "late = 3\n",
        "d.py": "",
        "unused.py": "",
    })
    closure = import_closure("pkg.a.top", {"pkg": root})
    assert list(closure) == ["pkg", "pkg.a", "pkg.a.near", "pkg.a.top", "pkg.b", "pkg.b.far", "pkg.c", "pkg.d"]
    assert closure["pkg.a"] == root / "a" / "__init__.py"


def test_a_module_outside_the_packages_is_refused(tmp_path):
    with pytest.raises(ValueError, match="'numpy' is not a module of pkg"):
        import_closure("numpy", {"pkg": tree(tmp_path / "pkg", {"__init__.py": ""})})


def copy_sources(tmp_path):
    """docvo and sim's ``*.py`` files copied under ``tmp_path`` (edited there, never in the tree)."""
    roots = {}
    for name, root in package_roots().items():
        shutil.copytree(root, tmp_path / name, ignore=lambda d, names: [n for n in names if n == "__pycache__" or n.endswith((".pyc", ".so"))])
        roots[name] = tmp_path / name
    return roots


def test_a_report_edit_leaves_the_cell_digest_and_a_correction_edit_changes_it(tmp_path):
    roots = copy_sources(tmp_path)
    module = "docvo.study.presets.basin.cell"
    base = closure_digest(module, roots)
    for report in ("docvo/study/presets/basin/report.py", "docvo/study/report.py", "docvo/study/tables.py", "docvo/viz/study_plots.py",
                   "docvo/cli/study.py", "docvo/study/campaign.py"):
        with open(tmp_path / report, "a") as f:
            f.write("# a comment\n")
    assert closure_digest(module, roots) == base
    for computing in ("docvo/correction/refine.py", "sim/render.py", "docvo/study/presets/basin/cell.py"):
        shutil.copy(package_roots()[computing.split("/")[0]].parent / computing, tmp_path / computing)
        with open(tmp_path / computing, "a") as f:
            f.write("# a comment\n")
        assert closure_digest(module, roots) != base, computing
        shutil.copy(package_roots()[computing.split("/")[0]].parent / computing, tmp_path / computing)
    assert closure_digest(module, roots) == base


@pytest.mark.parametrize("name", list(PRESETS))
def test_no_cell_closure_holds_report_code(name):
    """A preset's cell never imports a report (its own or a shared report helper), the CLI or viz."""
    closure = import_closure(f"docvo.study.presets.{PRESETS[name].package}.cell")
    report_side = ("docvo.study.report", "docvo.study.sequence_report", "docvo.study.tables", "docvo.study.verdicts",
                   "docvo.study.intervals", "docvo.study.campaign", "docvo.study.registry")
    assert not [m for m in closure if m.endswith(".report") or m.startswith(("docvo.viz", "docvo.cli")) or m in report_side]


#: Runs one toy cell of every preset in a fresh process; prints, per preset, the docvo and sim
#: modules imported while its cell ran (the machinery that runs a cell, imported first, excluded)
#: and the docvo classes its pickled result names.
RUN_CELLS = """
import io, json, pickle, sys
from docvo.study.campaign import campaign_cells, cell_settings, compute_cell
from docvo.study.registry import PRESETS
from docvo.study.settings import PresetSettings, StudyScene

s = PresetSettings(scene=StudyScene(scene="plane", frames=3, size=(32, 16), pair_frames=(2,)), trials=1, sequence_frames=3,
                   tuning_seeds=(100,), progress=False)
ours = lambda: {m for m in sys.modules if m.split(".")[0] in ("docvo", "sim")}

class Recorder(pickle.Unpickler):
    def find_class(self, module, name):
        self.names.add(f"{module}.{name}")
        return super().find_class(module, name)

def classes(data):
    r = Recorder(io.BytesIO(data))
    r.names = set()
    r.load()
    return sorted(n for n in r.names if n.startswith(("docvo.", "sim.")))

imported, pickled = {}, {}
for name, p in PRESETS.items():
    before = ours()
    result = compute_cell(p.package, cell_settings(s), campaign_cells(name, s)[0])
    imported[name] = sorted(ours() - before)
    pickled[name] = classes(pickle.dumps(result, protocol=5))
print(json.dumps({"imported": imported, "pickled": pickled}))
"""


@pytest.fixture(scope="module")
def toy_cells():
    """What a toy cell of every preset imported and pickled, run in a fresh process in the repository
    (so that mask-quality loads the shipped networks)."""
    done = subprocess.run([sys.executable, "-c", RUN_CELLS], capture_output=True, text=True, cwd=REPOSITORY, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


REPOSITORY = Path(__file__).resolve().parents[2]


@pytest.mark.gl
def test_every_module_a_cell_imports_is_in_its_static_closure(toy_cells):
    """Each docvo or sim module a toy cell imported (by statement, function-level import or string)
    is in the static closure of its cell module."""
    imported = toy_cells["imported"]
    assert imported["basin"], "the first cell imports its preset and the correction"
    if (REPOSITORY / "checkpoints" / "tiny_street" / "networks.pt").is_file():
        assert "docvo.networks.checkpoint" in imported["mask-quality"]  # a function-level import
    for name, modules in imported.items():
        closure = import_closure(f"docvo.study.presets.{PRESETS[name].package}.cell")
        assert set(modules) <= set(closure), (name, sorted(set(modules) - set(closure)))


#: The docvo classes stored cells pickle (the same at d8eaaad, whose stored cells report-only reads):
#: moving one of them makes every cell stored before unreadable.
PICKLED_CLASSES = {"docvo.correction.config.DOCConfig", "docvo.study.perturbations.PerturbationTable", "docvo.study.trials.TrialRecord"}


@pytest.mark.gl
def test_stored_cells_pickle_only_classes_whose_paths_stay(toy_cells):
    pickled = toy_cells["pickled"]
    assert set().union(*map(set, pickled.values())) <= PICKLED_CLASSES, pickled
    assert set(pickled["basin"]) == PICKLED_CLASSES
