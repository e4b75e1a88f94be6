"""No code from data (issue 37, class 2): a campaign folder is what collaborators send each other,
so ``docvo study`` never runs code a cell file carries.  A pickle whose loading would create a
marker file, stored as a cell under the old suffix (``KEY.pkl``) and under the new one
(``KEY.cell.json``), is never loaded by a rerun or by ``--report-only``: the rerun names the damaged
file, ignores the pickles, recomputes both cells and writes the reports of a fresh run;
``--report-only`` refuses with one line naming the file (a user error, no traceback)."""

import contextlib
import io
import os
import pickle
import shutil
from types import SimpleNamespace

import pytest

from docvo.cli import main

TOY = ["--preset", "basin", "--scene", "street", "--seeds", "0-1", "--size", "64x24", "--frames", "4",
       "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]
#: Files that are not the reports: the run's manifest, wall times, and the cells the tests damage.
NOT_REPORTS = (".docvo-run.json", "timings.json")


class TouchesMarker:
    """Unpickling it creates the directory ``marker``: what a hostile cell file would do."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.makedirs, (self.marker,))


def study(out, *extra):
    """``docvo study`` in this process: its ``returncode``, ``stdout`` and ``stderr``."""
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["study", *TOY, *extra, "--out", str(out)])
    return SimpleNamespace(returncode=code, stdout=stdout.getvalue(), stderr=stderr.getvalue())


def outputs(out):
    """Every report file of the campaign in ``out``, by path, with its bytes."""
    files = {str(f.relative_to(out)): f.read_bytes() for f in out.rglob("*") if f.is_file()}
    return {name: data for name, data in files.items() if name not in NOT_REPORTS and not name.startswith("cells/")}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory, gl_context):
    """A toy campaign (2 cells) run once into a fresh folder."""
    out = tmp_path_factory.mktemp("fresh") / "out"
    run = study(out)
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def plant(out, marker):
    """Replace the campaign's stored cells by hostile pickles: ``street-seed0`` under the store's
    own name, ``street-seed1`` under the old ``.pkl`` name."""
    hostile = pickle.dumps(TouchesMarker(str(marker)))
    for f in (out / "cells").iterdir():
        f.unlink()
    (out / "cells" / "street-seed0.cell.json").write_bytes(hostile)
    (out / "cells" / "street-seed1.pkl").write_bytes(hostile)


def test_report_only_never_loads_a_hostile_cell(fresh, tmp_path):
    """``--report-only`` over hostile cells: exit 1, one stderr line naming the damaged file, and the
    marker was never created."""
    out, marker = tmp_path / "out", tmp_path / "ran"
    shutil.copytree(fresh, out)
    plant(out, marker)
    run = study(out, "--report-only")
    assert not marker.exists(), "a cell file ran code"
    errors = [line for line in run.stderr.splitlines() if "error" in line]
    assert run.returncode == 1 and "Traceback" not in run.stderr
    assert len(errors) == 1 and str(out / "cells" / "street-seed0.cell.json") in errors[0], run.stderr


def test_a_rerun_never_loads_a_hostile_cell_and_recomputes_it(fresh, tmp_path):
    """A rerun over hostile cells: the marker is never created; stderr names the damaged file and
    the ignored pickle; both cells are recomputed into the reports of the fresh run, and the pickle
    is left in place."""
    out, marker = tmp_path / "out", tmp_path / "ran"
    shutil.copytree(fresh, out)
    plant(out, marker)
    run = study(out)
    assert not marker.exists(), "a cell file ran code"
    assert run.returncode == 0, run.stderr[-3000:]
    # (the rerun reads the cells hard-linked into OUT.new, docvo.data.run_directory)
    assert "cells/street-seed0.cell.json is not a strict JSON cell" in run.stderr and "ignoring 1 pickled cell file(s)" in run.stderr
    assert "reused" not in run.stderr and len(outputs(fresh)) >= 5 and outputs(out) == outputs(fresh)
    assert (out / "cells" / "street-seed1.pkl").exists()
    again = study(out, "--report-only")
    assert again.returncode == 0 and outputs(out) == outputs(fresh) and not marker.exists()


def test_a_folder_of_pickled_cells_alone_never_runs_them(tmp_path, gl_context):
    """A folder docvo never wrote holding only ``cells/*.pkl`` (case V08): whether docvo adopts or
    refuses it, neither a run nor ``--report-only`` loads the pickles."""
    out, marker = tmp_path / "out", tmp_path / "ran"
    (out / "cells").mkdir(parents=True)
    (out / "cells" / "street-seed0.pkl").write_bytes(pickle.dumps(TouchesMarker(str(marker))))
    for extra in (("--report-only",), ()):
        run = study(out, *extra)
        assert not marker.exists(), f"a cell file ran code under {extra}"
        assert run.returncode in (0, 1) and "Traceback" not in run.stderr, run.stderr[-3000:]
