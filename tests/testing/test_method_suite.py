"""The plug-in path end to end: the example method written outside docvo (``examples/``) runs
through ``docvo study`` and through the packaged property suite from pytest, and a deliberately
broken method fails the suite with the drawn example that breaks it (rendered scenes: needs GL)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from docvo.cli import main

ROOT = Path(__file__).resolve().parents[2]
LBFGS = f"{ROOT / 'examples' / 'lbfgs_alignment.py'}:LBFGSAlignment"
DRIFTING = f"{ROOT / 'examples' / 'drifting_method.py'}:DriftingDOC"

# The suite runs share one render cache (module-scoped), so keep them on one test process.
pytestmark = [pytest.mark.gl, pytest.mark.xdist_group("method_suite")]


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    """One render cache for the suite runs: the first renders the suite's sequences, the rest read them."""
    return tmp_path_factory.mktemp("render-cache")


def _suite(method: str, cache: Path, examples: int) -> subprocess.CompletedProcess:
    env = {**os.environ, "DOCVO_RENDER_CACHE": str(cache), "DOCVO_SUITE_EXAMPLES": str(examples),
           "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    # -p no:docvo -p MODULE: the plugin once, whether or not its entry point is installed
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:docvo", "-p", "docvo.testing.pytest_plugin",
           "--pyargs", "docvo.testing.method_suite", "--docvo-method", method]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cache, timeout=900)


def test_the_example_method_passes_the_packaged_suite(cache):
    r = _suite(LBFGS, cache, 1)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "3 passed" in r.stdout


def test_a_broken_method_fails_with_the_example_that_breaks_it(cache):
    """The fixed-point property fails for DOC + 0.3 deg, and the report shows the drawn problem."""
    r = _suite(DRIFTING, cache, 1)
    assert r.returncode == 1
    # hypothesis heads the drawn example "Failing test case" without shrinking ("Falsifying example" with it)
    assert "test_returns_the_truth_when_started_at_the_truth" in r.stdout
    assert "Failing test case" in r.stdout or "Falsifying example" in r.stdout
    assert "RenderedPair(scene='street'" in r.stdout and "started at the truth moved 0.3" in r.stdout


def test_the_example_method_runs_through_the_basin_preset(tmp_path):
    """``--method`` adds the example's row beside the preset's, in the same summary and CSV."""
    args = ["study", "--preset", "basin", "--method", LBFGS, "--size", "64x24", "--frames", "4", "--pairs", "2",
            "--trials", "1", "--no-progress", "--workers", "0", "--out", str(tmp_path)]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "LBFGS (kornia warp)" in summary["configurations"] and summary["method_failures"] == []
    assert "LBFGS (kornia warp)" in (tmp_path / "trials.csv").read_text()
    assert list(summary["configurations"])[0] == "DOC lr=0.005"


def test_a_preset_without_methods_refuses_one(tmp_path, capsys):
    """--method on a preset that runs no extra methods is a user error naming the presets that do."""
    assert main(["study", "--preset", "lr", "--method", LBFGS, "--out", str(tmp_path), "--workers", "0"]) == 1
    err = capsys.readouterr().err
    assert "--method works with the presets" in err and all(p in err for p in ("basin", "masks", "optimizers"))


def test_the_example_method_runs_a_sequence(tmp_path):
    """``docvo run --method`` takes an import path beside the built-ins: both rows are evaluated and
    the example's trajectory is written under its slug."""
    out = tmp_path / "run"
    assert main(["run", "analytic", "--frames", "3", "--working-size", "96x32", "--method", "doc", LBFGS, "--no-progress",
                 "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert "doc" in json.dumps(metrics) and "lbfgs_alignment" in json.dumps(metrics)
    assert (out / "trajectory_lbfgs_alignment_LBFGSAlignment.kitti.txt").is_file()
