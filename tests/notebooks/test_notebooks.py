"""Execute every teaching notebook (``notebooks/NN_*.py``, jupytext py:percent) top to bottom.

Each ``.py`` file is read with jupytext, run with nbclient in a fresh kernel whose working directory
is a temporary directory (nothing lands in the repository), and the test fails when a cell raises.
The heavier lessons run with smaller settings (:data:`TEST_PARAMETERS`); with the ``slow`` marker,
every lesson also runs as written.

The kernel: a kernelspec named ``python3`` is written into a temporary directory and points at
``sys.executable`` (the interpreter running pytest, i.e. the venv's), so the test needs no
``ipykernel install`` by hand and cannot pick up another Python from ``PATH`` (the venv's own
``share/jupyter/kernels/python3`` spec runs plain ``python``).  Its environment pins one thread for
OpenMP, MKL and numba (the machine is shared; competing threads slowed the correction many times) and
uses Jupyter's inline matplotlib backend, as a student's kernel does.
"""

from __future__ import annotations

import ast
import json
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))
#: Per-cell limit (seconds); the notebooks aim at well under a minute each in total.
CELL_TIMEOUT = 300
THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
#: Jupyter's own backend (what a kernel uses when nothing else is set), also for headless runs.
INLINE = "module://matplotlib_inline.backend_inline"


#: Smaller settings the suite runs the heavier lessons with, injected as a cell after the
#: ``parameters`` cell (papermill's convention): fewer trials, pairs, seeds and steps, the same code.
#: ``test_notebook_executes_as_written`` (marker ``slow``) runs every lesson with its own values.
TEST_PARAMETERS = {
    "03_masks": "FRAMES = 4\nPAIR = 3\nTRIALS = 2",
    "04_convergence": "PAIRS = (2,)\nTRIALS = 2\nLEARNING_RATES = (1e-3, 5e-3, 2e-2)",
    "05_pipeline": "FRAMES = 12",
    "06_networks": "STEPS = 10",
    "08_test_your_own_method": "SEEDS = (5,)\nPAIRS = (2,)\nSUITE_EXAMPLES = 1",
}


@pytest.fixture(scope="session")
def kernel_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory of kernelspecs holding ``python3`` -> this interpreter."""
    root = tmp_path_factory.mktemp("kernels")
    spec = root / "python3"
    spec.mkdir()
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "docvo test kernel",
        "language": "python",
        "env": {**THREAD_ENV, "MPLBACKEND": INLINE},
    }))
    return root


def test_notebooks_found() -> None:
    assert len(NOTEBOOKS) == 8, [p.name for p in NOTEBOOKS]


def test_every_lesson_ends_with_a_try_it_and_its_expected_outcome() -> None:
    jupytext = pytest.importorskip("jupytext")
    for path in NOTEBOOKS:
        cells = [c.source for c in jupytext.read(path).cells if c.cell_type == "markdown"]
        tries = [c for c in cells if "**Try it.**" in c]
        assert tries and "Expected" in tries[-1], f"{path.name} has no 'Try it' with its expected outcome"


def nb_source(nb) -> str:
    return "\n".join(c.source for c in nb.cells if c.cell_type == "code")


def _parameters_cell_first(nb) -> None:
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "notebook has no code cell"
    first = code[0]
    assert "parameters" in first.metadata.get("tags", []), "the first code cell must be tagged 'parameters'"
    assert "torch.set_num_threads(1)" in first.source
    # Jupyter's inline backend, as a student's own plt.show() needs: no lesson forces another
    assert "MPLBACKEND" not in nb_source(nb) and "matplotlib.use(" not in nb_source(nb)


def assigned_names(source: str) -> set[str]:
    """The names a cell's top-level statements assign."""
    return {t.id for node in ast.parse(source).body if isinstance(node, ast.Assign)
            for t in node.targets if isinstance(t, ast.Name)}


def test_test_parameters_override_only_names_the_lessons_define() -> None:
    """A typo in :data:`TEST_PARAMETERS` would leave the lesson at its own (slower) value silently."""
    jupytext = pytest.importorskip("jupytext")
    stems = {p.stem: p for p in NOTEBOOKS}
    assert set(TEST_PARAMETERS) <= set(stems), set(TEST_PARAMETERS) - set(stems)
    for stem, source in TEST_PARAMETERS.items():
        first = next(c for c in jupytext.read(stems[stem]).cells if c.cell_type == "code")
        unknown = assigned_names(source) - assigned_names(first.source)
        assert not unknown, f"{stem}: TEST_PARAMETERS sets {sorted(unknown)}, which its parameters cell does not define"


def _execute(path: Path, kernel_dir: Path, tmp_path: Path, as_written: bool) -> None:
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    nbformat = pytest.importorskip("nbformat")
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager

    nb = jupytext.read(path)
    _parameters_cell_first(nb)
    if not as_written and path.stem in TEST_PARAMETERS:
        first = next(i for i, c in enumerate(nb.cells) if c.cell_type == "code")
        nb.cells.insert(first + 1, nbformat.v4.new_code_cell(TEST_PARAMETERS[path.stem], metadata={"tags": ["injected-parameters"]}))
    ksm = KernelSpecManager(kernel_dirs=[str(kernel_dir)], ensure_native_kernel=False)
    km = KernelManager(kernel_name="python3", kernel_spec_manager=ksm)
    client = nbclient.NotebookClient(
        nb, km=km, kernel_name="python3", timeout=CELL_TIMEOUT,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    before = sorted(p.name for p in (ROOT / "notebooks").iterdir())
    t0 = time.perf_counter()
    client.execute(cwd=str(tmp_path))
    seconds = time.perf_counter() - t0
    print(f"{path.name}: {seconds:.1f} s")
    assert sorted(p.name for p in (ROOT / "notebooks").iterdir()) == before, "the notebook wrote into notebooks/"
    images = sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                 if "image/png" in o.get("data", {}))
    assert images >= 1, "the notebook showed no picture"


@pytest.mark.gl
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path: Path, kernel_dir: Path, tmp_path: Path) -> None:
    """Every lesson runs top to bottom without an error and shows a picture (with
    :data:`TEST_PARAMETERS` where it has them)."""
    _execute(path, kernel_dir, tmp_path, as_written=False)


@pytest.mark.gl
@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if p.stem in TEST_PARAMETERS], ids=lambda p: p.stem)
def test_notebook_executes_as_written(path: Path, kernel_dir: Path, tmp_path: Path) -> None:
    """The lessons that the suite runs with smaller settings, with their own (what a student runs)."""
    _execute(path, kernel_dir, tmp_path, as_written=True)


def test_a_students_own_plot_shows_in_a_lesson_kernel(kernel_dir: Path, tmp_path: Path) -> None:
    """``plt.plot(...); plt.show()`` in a cell gives an image, as in Jupyter (the lessons force no
    headless backend that would swallow it)."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("import matplotlib.pyplot as plt\nplt.plot([0, 1], [1, 0]); plt.show()")])
    ksm = KernelSpecManager(kernel_dirs=[str(kernel_dir)], ensure_native_kernel=False)
    km = KernelManager(kernel_name="python3", kernel_spec_manager=ksm)
    nbclient.NotebookClient(nb, km=km, kernel_name="python3", timeout=120).execute(cwd=str(tmp_path))
    assert any("image/png" in o.get("data", {}) for o in nb.cells[0].outputs), nb.cells[0].outputs
