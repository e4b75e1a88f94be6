"""The benchmark scripts run end to end on small inputs (the README's speed figures come from them)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _run(*argv: str) -> str:
    out = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=300, env=ENV)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_iteration_cost_prints_positive_finite_split_for_doc_and_doc_plus():
    out = _run(str(BENCH / "bench_iteration_cost.py"), "--size", "64x32", "--reps", "2")
    got = {line.split()[0]: [float(v) for v in line.split()[1:]] for line in out.splitlines()
           if line.split() and line.split()[0] in ("DOC", "DOC+")}
    assert set(got) == {"DOC", "DOC+"}, out
    for name, (setup, per_iter, full) in got.items():
        assert all(math.isfinite(v) for v in (setup, per_iter, full)), (name, out)
        assert setup > 0 and full > 0, (name, out)
        # call(20) is set-up plus 20 iterations by construction of the split; the figures are printed
        # to 0.01 ms, so 20 * per_iter carries up to 0.1 ms of rounding.
        assert math.isclose(full, setup + 20 * per_iter, abs_tol=0.11), (name, out)


def test_iteration_cost_refuses_a_malformed_size():
    out = subprocess.run([sys.executable, str(BENCH / "bench_iteration_cost.py"), "--size", "64"],
                         capture_output=True, text=True, timeout=60, env=ENV)
    assert out.returncode == 2 and "--size must look like 832x256" in out.stderr


def test_correction_benchmark_quick_run_times_every_method():
    out = _run(str(BENCH / "bench_correction.py"), "--quick", "--no-memory", "--no-pipeline",
               "--sections", "single", "--scenes", "two-planes")
    methods = ["DOC docvo fused", "DOC docvo autograd", "DOC reference (Monodepth2 layers)", "DOC kornia",
               "DOC+ docvo fused", "DOC+ docvo autograd"]
    for m in methods:
        line = next((line for line in out.splitlines() if line.startswith(m + " ")), None)
        assert line is not None, (m, out)
        ms, fps, ratio = (float(v) for v in line[len(m):].split()[:3])
        assert ms > 0 and math.isclose(fps, 1e3 / (20 * ms), rel_tol=0.02), (m, line)
        assert ratio > 0, (m, line)
