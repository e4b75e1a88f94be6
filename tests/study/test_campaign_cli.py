"""``docvo study`` campaigns end to end at toy size on real Dask workers (rendered scenes: needs GL):
outputs byte-identical for 1 and 2 workers and after a worker is killed mid-campaign, reruns
compute only missing cells, pooled figures printed with their intervals, and one clear line when
the scheduler cannot be reached."""

import json
import os
import socket
import subprocess
import sys

import pytest

from docvo.cli import main

TOY = ["--preset", "basin", "--scene", "street", "room", "--seeds", "0-1", "--size", "64x24", "--frames", "4",
       "--pairs", "2", "3", "--trials", "1", "--no-progress"]
#: Every output but timings.json and the cell store: these must not depend on how the cells ran.
OUTPUTS = ("summary.json", "summary.md", "trials.csv", "perturbations/seed0.csv", "perturbations/seed1.csv",
           "convergence_frequency.png", "error_per_iteration.png", "final_errors.png", "paired_differences.png")
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def study(out, *extra, env=ENV):
    """``docvo study`` in a subprocess (a killed worker must not take the test process with it)."""
    return subprocess.run([sys.executable, "-m", "docvo.cli", "study", *TOY, *extra, "--out", str(out)],
                          capture_output=True, text=True, timeout=400, env=env)


def outputs(out):
    return {name: (out / name).read_bytes() for name in OUTPUTS}


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory, gl_context):
    """The reference campaign: 4 cells (street and room, seeds 0 and 1) on one worker."""
    out = tmp_path_factory.mktemp("one_worker")
    run = study(out, "--workers", "1")
    assert run.returncode == 0, run.stderr[-3000:]
    return out, run


def test_campaign_prints_pooled_success_with_wilson_intervals(one_worker):
    """Every configuration is printed pooled over the 4 cells with its interval, and the CSV has the
    scene and seed of every trial."""
    out, run = one_worker
    assert "pooled over 4 cells (street-seed0, street-seed1, room-seed0, room-seed1)" in run.stdout
    assert run.stdout.count("%  [") + run.stdout.count(" % [") >= 4, run.stdout
    doc = json.loads((out / "summary.json").read_text())
    assert doc["cells"] == ["street-seed0", "street-seed1", "room-seed0", "room-seed1"]
    rows = (out / "trials.csv").read_text().splitlines()[1:]
    assert {tuple(r.split(",")[:2]) for r in rows} == {("street", "0"), ("street", "1"), ("room", "0"), ("room", "1")}


def test_two_workers_give_byte_identical_outputs(one_worker, tmp_path):
    """Cells finish in another order on two workers; every output is still byte-identical."""
    run = study(tmp_path, "--workers", "2")
    assert run.returncode == 0, run.stderr[-3000:]
    assert outputs(tmp_path) == outputs(one_worker[0])


def test_a_killed_worker_is_retried_and_the_outputs_are_unchanged(one_worker, tmp_path):
    """The first cell to start SIGKILLs its worker (DOCVO_KILL_WORKER_ONCE); Dask restarts the worker,
    reruns the cell, and the campaign's outputs equal the undisturbed run's."""
    marker = tmp_path / "killed"
    run = study(tmp_path / "out", "--workers", "2", env={**ENV, "DOCVO_KILL_WORKER_ONCE": str(marker)})
    assert run.returncode == 0, run.stderr[-3000:]
    assert marker.exists()  # a worker really died
    assert outputs(tmp_path / "out") == outputs(one_worker[0])


def test_a_rerun_computes_only_the_missing_cells(one_worker, tmp_path):
    """With two of the four cells already stored, a rerun reuses them and computes the other two;
    a complete rerun computes nothing; the outputs stay identical."""
    out = tmp_path / "out"
    (out / "cells").mkdir(parents=True)
    for f in sorted((one_worker[0] / "cells").glob("street-*")):
        (out / "cells" / f.name).write_bytes(f.read_bytes())
    run = study(out, "--workers", "0")
    assert run.returncode == 0, run.stderr[-3000:]
    assert "2 of 4 reused" in run.stderr
    assert outputs(out) == outputs(one_worker[0])
    again = study(out, "--workers", "0")
    assert "4 of 4 reused" in again.stderr and outputs(out) == outputs(one_worker[0])


def test_an_unreachable_scheduler_is_one_clear_line(tmp_path, capsys):
    """A scheduler address nobody listens on: exit 1 and one line naming the address."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    assert main(["study", *TOY, "--scheduler", address, "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cannot reach the Dask scheduler at {address}" in err[0], err
