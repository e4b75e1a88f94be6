"""One thread bound for all of torch, numba and BLAS (docvo.threads): the counts each pool reports,
their restoration after a block, and the threads a whole ``docvo run --threads N`` keeps busy."""

import json
import os
import subprocess
import sys

import pytest

from docvo.threads import limit_threads, thread_counts, threads_limited

#: A child that runs DOC on the analytic corridor through the CLI with ``--threads N``, then reports
#: how many of its threads used at least 10 % of the busiest one's CPU time.
CHILD = r"""
import json, sys, psutil
from docvo.cli import main
from docvo.threads import thread_counts
n, out = sys.argv[1], sys.argv[2]
assert main(["run", "analytic", "--method", "doc", "--frames", "10", "--working-size", "160x48", "--threads", n,
             "--no-progress", "--error-map-frames", "0", "--out", out]) == 0
times = [t.user_time + t.system_time for t in psutil.Process().threads()]
busy = [t for t in times if t >= 0.1 * max(times)]
print(json.dumps({"busy": len(busy), "counts": thread_counts()}))
"""


def test_limit_threads_bounds_every_pool_and_the_block_form_restores_them():
    before = thread_counts()
    with threads_limited(1):
        inside = thread_counts()
        assert inside["torch"] == 1 and inside["numba"] == 1 and inside["blas"] in (0, 1)
    assert thread_counts() == before


def test_limit_threads_refuses_non_positive_and_non_integer_counts():
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="threads must be an integer >= 1"):
            limit_threads(bad)


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs two cores to tell one busy thread from two")
def test_run_with_threads_1_keeps_one_thread_busy_and_threads_2_two(tmp_path):
    """No thread variables in the environment (so numba and BLAS start with a thread per core):
    ``--threads 1`` leaves one busy thread (numba's pool bounded too; before, numba took every
    core), ``--threads 2`` at least two (so the count does see a second pool thread)."""
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
    seen = {}
    for n in (1, 2):
        run = subprocess.run([sys.executable, "-c", CHILD, str(n), str(tmp_path / f"run{n}")],
                             capture_output=True, text=True, timeout=300, env=env)
        assert run.returncode == 0, run.stderr[-2000:]
        seen[n] = json.loads(run.stdout.strip().splitlines()[-1])
    assert seen[1]["busy"] == 1, seen
    assert seen[1]["counts"]["numba"] == 1 and seen[1]["counts"]["torch"] == 1
    assert seen[2]["busy"] >= 2, seen
