"""The benchmark scripts run end to end on small inputs (the README's speed figures come from them),
time methods that agree, and fail when they do not."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
QUICK_SINGLE = ("--quick", "--no-memory", "--no-pipeline", "--sections", "single", "--scenes", "two-planes")


def _run(*argv: str, returncode: int = 0) -> subprocess.CompletedProcess:
    out = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=300, env=ENV)
    assert out.returncode == returncode, (out.returncode, out.stdout[-2000:], out.stderr[-2000:])
    return out


def test_iteration_cost_prints_positive_finite_split_for_doc_and_doc_plus():
    """Set-up, per-iteration and whole-call times are finite and positive for DOC and DOC+, and 20
    iterations cost more than none (the iterations ran)."""
    out = _run(str(BENCH / "bench_iteration_cost.py"), "--size", "64x32", "--reps", "2").stdout
    got = {line.split()[0]: [float(v) for v in line.split()[1:]] for line in out.splitlines()
           if line.split() and line.split()[0] in ("DOC", "DOC+")}
    assert set(got) == {"DOC", "DOC+"}, out
    for name, (setup, per_iter, full) in got.items():
        assert all(math.isfinite(v) for v in (setup, per_iter, full)), (name, out)
        assert setup > 0 and per_iter > 0 and full > setup, (name, out)


def test_iteration_cost_refuses_a_malformed_size():
    out = _run(str(BENCH / "bench_iteration_cost.py"), "--size", "64", returncode=2)
    assert "--size must look like 832x256" in out.stderr


def _disagreement(stdout: str) -> dict[str, float]:
    line = next((ln for ln in stdout.splitlines() if ln.startswith("max |xi - xi_fused|: ")), None)
    assert line is not None, stdout
    return {m[0]: float(m[1]) for m in re.findall(r"(DOC\+? docvo autograd) ([-+0-9.e]+|nan|inf)", line)}


def test_correction_benchmark_times_every_method_checks_agreement_and_fails_on_disagreement():
    """Every method is timed (positive ms/iter, FPS = 1000 / (20 ms), ratio to fused > 0); the fused
    and autograd paths, which minimise the same energy, end within 1e-4 of each other for DOC and
    DOC+ but not bit-identically (float32 round-off), so with ``--tolerance 0`` the script must exit
    with status 1 and say so.  (One run checks both: the script is the slowest test of the suite.)"""
    out = _run(str(BENCH / "bench_correction.py"), *QUICK_SINGLE, "--tolerance", "0", returncode=1)
    methods = ["DOC docvo fused", "DOC docvo autograd", "DOC reference (Monodepth2 layers)", "DOC kornia",
               "DOC+ docvo fused", "DOC+ docvo autograd"]
    for m in methods:
        line = next((line for line in out.stdout.splitlines() if line.startswith(m + " ")), None)
        assert line is not None, (m, out.stdout)
        ms, fps, ratio = (float(v) for v in line[len(m):].split()[:3])
        assert ms > 0 and math.isclose(fps, 1e3 / (20 * ms), rel_tol=0.02), (m, line)
        assert ratio > 0, (m, line)
    gaps = _disagreement(out.stdout)
    assert set(gaps) == {"DOC docvo autograd", "DOC+ docvo autograd"}, out.stdout
    assert all(0 < v <= 1e-4 for v in gaps.values()), gaps
    assert "methods of the same energy disagree" in out.stderr and "--tolerance 0" in out.stderr


def _campaign_rows(out: str, workers: set[int]) -> dict[int, float]:
    rows = {int(line.split()[0]): float(line.split()[2]) for line in out.splitlines()
            if line.split() and line.split()[0] in {str(w) for w in workers}}
    assert set(rows) == workers and all(v > 0 for v in rows.values()), out
    assert re.search(r"shipped per task: \d+ bytes", out) and "returned per cell" in out, out
    return rows


def test_campaign_benchmark_measures_in_process_throughput_and_shipped_sizes(gl_context):
    """bench_campaign.py --quick --workers 0: a positive throughput in this process and the sizes
    shipped per task and returned per cell."""
    _campaign_rows(_run(str(BENCH / "bench_campaign.py"), "--quick", "--workers", "0").stdout, {0})


@pytest.mark.slow
def test_campaign_benchmark_measures_in_process_and_two_workers_with_identical_outputs(gl_context):
    """bench_campaign.py --quick --workers 0 2: a positive throughput in this process and on 2 Dask
    workers, and the same outputs from both (slow: a cluster start; that the outputs do not depend
    on the workers is also checked by tests/study/test_campaign_cli.py and test_execution.py)."""
    out = _run(str(BENCH / "bench_campaign.py"), "--quick", "--workers", "0", "2").stdout
    _campaign_rows(out, {0, 2})
    assert "outputs byte-identical across worker counts: True" in out, out


def test_speed_figure_is_readable_and_names_the_host(monkeypatch):
    """The README's speed figure (``--figure``), drawn from made-up timings of every method the
    benchmark times: every bar visible, no text on text, the legend outside, DOC and DOC+ in their
    family colours, and the title (with the host's LLVM target) kept."""
    import importlib.util

    from matplotlib.colors import to_rgb

    import docvo.viz.figures as figures
    from docvo.testing.figures import problems
    from docvo.viz.style import FAMILY_COLOURS, family

    spec = importlib.util.spec_from_file_location("bench_correction", BENCH / "bench_correction.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path, dpi=120: drawn.append(fig))
    seconds = {"DOC docvo fused": 0.5, "DOC docvo autograd": 2.1, "DOC reference (Monodepth2 layers)": 1.5,
               "DOC kornia": 2.8, "DOC+ docvo fused": 0.9, "DOC+ docvo autograd": 3.9}
    title = f"two-planes 832x256, 20 iterations, {bench.llvm_target()}, load 1.0"
    bench.speed_figure(dict(seconds, title=title), "unused.png")
    fig = drawn[0]
    found = problems(fig)
    assert not any(found.values()), found
    ax = fig.axes[0]
    assert ax.get_title() == title
    edges = {label.get_text(): patch.get_edgecolor()[:3] for label, patch in zip(ax.get_yticklabels(), ax.patches)}
    assert len(edges) == len(seconds)
    for name, colour in edges.items():
        assert np.allclose(colour, to_rgb(FAMILY_COLOURS[family(name)])), name
