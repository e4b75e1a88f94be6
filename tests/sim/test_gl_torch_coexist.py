"""Rendering and PyTorch's optimisers in one process (Mesa's LLVM vs Triton's LLVM)."""

import subprocess
import sys

import pytest

SCRIPT = """
import sim.sequence as ss
seq = ss.generate_sequence("plane", 2, (32, 16), seed=0, progress=False)
import torch
torch.optim.Adam([torch.zeros(3, requires_grad=True)], lr=1e-3)
print("ok")
"""


@pytest.mark.gl
def test_optimizer_after_rendering_does_not_crash():
    """Rendering first and creating a torch optimizer afterwards works (it segfaulted before
    sim.gl.preload_torch_compiler)."""
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")
