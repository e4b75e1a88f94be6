"""sim.gl: platform selection errors that say how to fix them, and rendering and PyTorch's optimisers in
one process (Mesa's LLVM vs Triton's LLVM)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from sim.gl import select_platform


def test_unknown_gl_platform():
    with pytest.raises(ValueError, match="egl"):
        select_platform("wayland")


def test_broken_gl_platform_error_says_how_to_fix():
    """With a platform that cannot start here, the error names the fix (packages, env var)."""
    code = ("from sim.render import Renderer; from sim.scenes import build_scene; "
            "from sim.camera import PinholeCamera; from sim.gl import GLUnavailableError\n"
            "try:\n Renderer(build_scene('plane', 0, texture_size=16), PinholeCamera.default(8, 8))\n"
            "except GLUnavailableError as e:\n print('ERR', e)\nelse:\n print('OK')")
    env = dict(os.environ, PYOPENGL_PLATFORM="osmesa")
    env.pop("SIM_GL_PLATFORM", None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60).stdout
    if out.startswith("OK"):
        pytest.skip("OSMesa works on this machine")
    assert "ERR" in out and "libosmesa6" in out and "PYOPENGL_PLATFORM" in out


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
