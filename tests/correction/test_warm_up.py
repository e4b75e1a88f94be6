"""``warm_up`` calls every disk-cached fused kernel, so that a process that ran it (the suite's
controller, a study before its timed rows) leaves no kernel for a later process to compile."""

import subprocess
import sys

import pytest

pytest.importorskip("numba")

#: In a fresh interpreter: warm up, then list every ``cache=True`` kernel of the fused module with
#: the number of type signatures it now holds (0 = never called).
CHILD = r"""
import json, torch
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher
from docvo.correction.fused import kernels
from docvo.correction.warm_up import warm_up
warm_up(dtypes=(torch.float32, torch.float64), triplet=True)
cached = {name: len(f.signatures) for name, f in vars(kernels).items()
          if isinstance(f, CPUDispatcher) and not isinstance(f._cache, NullCache)}   # cache=True
print(json.dumps(cached))
"""


def test_warm_up_calls_every_cached_kernel_in_both_dtypes():
    import json
    import os

    run = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=600,
                         env={**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"})
    assert run.returncode == 0, run.stderr[-2000:]
    cached = json.loads(run.stdout.strip().splitlines()[-1])
    assert {"stats_pass", "accumulate_pass", "loss_pass", "normal_pass", "count_valid_kernel", "pack_kernel"} <= set(cached), cached
    never = [name for name, n in cached.items() if n == 0]
    assert not never, f"kernels warm_up never calls: {never}"
    assert all(n >= 2 for name, n in cached.items() if name != "pack_kernel"), cached   # float32 and float64
