"""``docvo study`` campaigns end to end at toy size (rendered scenes: needs GL): outputs
byte-identical whether the cells ran in this process or on two real Dask workers one of which is
killed mid-campaign, reruns compute only missing cells, figures over cells printed with their
intervals, ``--report-only`` printing and writing what the run did from the stored cells alone
(missing cells one clear line). (An unreachable scheduler: tests/cli/test_study.py.)"""

import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
from types import SimpleNamespace

import pytest

from docvo.cli import main
from docvo.data.run_directory import MANIFEST

# Its module-scoped fixture is built once per test process: keep the module's tests on one (make test's --dist loadgroup).
pytestmark = pytest.mark.xdist_group("campaign_cli")

TOY = ["--preset", "basin", "--scene", "street", "--seeds", "0-1", "--size", "64x24", "--frames", "4",
       "--pairs", "2", "3", "--trials", "1", "--no-progress"]
#: Every output but timings.json and the cell store: these must not depend on how the cells ran.
OUTPUTS = ("summary.json", "summary.md", "trials.csv", "perturbations/street-seed0.csv", "perturbations/street-seed1.csv",
           "convergence_frequency.png", "error_per_iteration.png", "final_errors.png", "paired_differences.png")
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def study(out, *extra, env=ENV):
    """``docvo study`` in a subprocess (a killed worker must not take the test process with it)."""
    return subprocess.run([sys.executable, "-m", "docvo.cli", "study", *TOY, *extra, "--out", str(out)],
                          capture_output=True, text=True, timeout=400, env=env)


def study_here(out, *extra):
    """``docvo study --workers 0`` in this process (no interpreter or cluster to start): the
    ``returncode``, ``stdout`` and ``stderr`` of the call."""
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["study", *TOY, "--workers", "0", *extra, "--out", str(out)])
    return SimpleNamespace(returncode=code, stdout=stdout.getvalue(), stderr=stderr.getvalue())


def outputs(out):
    return {name: (out / name).read_bytes() for name in OUTPUTS}


@pytest.fixture(scope="module")
def in_process(tmp_path_factory, gl_context):
    """The reference campaign: 2 cells (street, seeds 0 and 1) computed in this process."""
    out = tmp_path_factory.mktemp("in_process")
    run = study_here(out)
    assert run.returncode == 0, run.stderr[-3000:]
    return out, run


def test_campaign_prints_success_over_cells_with_t_intervals(in_process):
    """Every configuration is printed as its mean over the 2 cells with its t interval, and the CSV
    has the scene and seed of every trial."""
    out, run = in_process
    assert "over 2 cells (street-seed0, street-seed1); success, mean over cells (95 % t):" in run.stdout
    assert run.stdout.count("%  [") + run.stdout.count(" % [") >= 4, run.stdout
    doc = json.loads((out / "summary.json").read_text())
    assert doc["cells"] == ["street-seed0", "street-seed1"]
    rows = (out / "trials.csv").read_text().splitlines()[1:]
    assert {tuple(r.split(",")[:2]) for r in rows} == {("street", "0"), ("street", "1")}


def test_two_workers_one_killed_give_the_outputs_of_one_process(in_process, tmp_path):
    """On two Dask workers the cells finish in another order, and the first cell to start SIGKILLs
    its worker (DOCVO_KILL_WORKER_ONCE); Dask restarts the worker and reruns the cell. Every output
    is still byte-identical to the in-process run's."""
    marker = tmp_path / "killed"
    run = study(tmp_path / "out", "--workers", "2", env={**ENV, "DOCVO_KILL_WORKER_ONCE": str(marker)})
    assert run.returncode == 0, run.stderr[-3000:]
    assert marker.exists()  # a worker really died
    assert outputs(tmp_path / "out") == outputs(in_process[0])


def test_a_rerun_computes_only_the_missing_cells(in_process, tmp_path):
    """With one of the two cells already stored by a run that was stopped (its manifest says
    so), a rerun reuses it and computes the other; a complete rerun computes nothing; the outputs
    stay identical."""
    out = tmp_path / "out"
    (out / "cells").mkdir(parents=True)
    (out / MANIFEST).write_text(json.dumps({"command": "study", "status": "interrupted"}))
    for f in sorted((in_process[0] / "cells").glob("street-seed0*")):
        (out / "cells" / f.name).write_bytes(f.read_bytes())
    run = study_here(out)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "1 of 2 reused" in run.stderr
    assert outputs(out) == outputs(in_process[0])
    again = study_here(out)
    assert "2 of 2 reused" in again.stderr and outputs(out) == outputs(in_process[0])


def test_report_only_prints_and_writes_what_the_run_did(in_process, tmp_path):
    """``--report-only`` on a copy of the run: the same summary lines and output bytes, no cell
    computed (the cell files are untouched); a seed never computed is one line naming its key."""
    out = tmp_path / "out"
    shutil.copytree(in_process[0], out)
    cells = {f.name: f.read_bytes() for f in (out / "cells").iterdir()}
    run = study_here(out, "--report-only")
    assert run.returncode == 0, run.stderr[-3000:]
    lines = lambda text: [line for line in text.splitlines() if not line.startswith("outputs in")]  # noqa: E731
    assert lines(run.stdout) == lines(in_process[1].stdout) and run.stderr == ""
    assert outputs(out) == outputs(in_process[0]) and {f.name: f.read_bytes() for f in (out / "cells").iterdir()} == cells
    missing = study_here(out, "--report-only", "--seeds", "0-2")
    assert missing.returncode == 1 and missing.stderr.strip().splitlines() == [
        f"docvo study: error: 1 of 3 cells are not stored in {out / 'cells'}: street-seed2"]


def test_a_rerun_with_fewer_seeds_replaces_the_report_and_keeps_every_cell(in_process, tmp_path):
    """The campaign owns its folder: a rerun on seed 0 alone leaves no seed-1 report file beside
    the new report, and the seed-1 cell stays stored for a later rerun on both seeds."""
    out = tmp_path / "out"
    shutil.copytree(in_process[0], out)
    run = study_here(out, "--seeds", "0")
    assert run.returncode == 0, run.stderr[-3000:]
    assert "1 of 1 reused" in run.stderr
    assert json.loads((out / "summary.json").read_text())["cells"] == ["street-seed0"]
    assert sorted(p.name for p in (out / "perturbations").iterdir()) == ["street-seed0.csv"]
    assert {p.name.split(".")[0] for p in (out / "cells").glob("*.cell.json")} == {"street-seed0", "street-seed1"}
    assert not (tmp_path / "out.new").exists() and not (tmp_path / "out.old").exists()
    both = study_here(out)
    assert "2 of 2 reused" in both.stderr and outputs(out) == outputs(in_process[0])
