"""The Makefile's install options for a small CPU install (checked with make's dry run: nothing is
installed): TORCH_INDEX_URL installs torch from that index before docvo, VENV_FLAGS reaches venv."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _dry_run(*assignments: str, target: str = ".venv/.runtime") -> list[str]:
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    out = subprocess.run(["make", "-n", "-B", target, *assignments], cwd=ROOT, capture_output=True, text=True, check=True)
    return out.stdout.splitlines()


def test_torch_index_url_installs_torch_first():
    lines = _dry_run("TORCH_INDEX_URL=https://example.invalid/whl/cpu", "VENV_FLAGS=--system-site-packages")
    torch_line = next(i for i, l in enumerate(lines) if "install -q torch --index-url https://example.invalid/whl/cpu" in l)
    docvo_line = next(i for i, l in enumerate(lines) if l.endswith("install -q -e ."))
    assert torch_line < docvo_line
    assert any("-m venv --system-site-packages .venv" in l for l in lines)


def test_the_default_install_is_plain_pypi():
    lines = _dry_run()
    assert not any("index-url" in l for l in lines) and any(l.endswith("install -q -e .") for l in lines)


def test_the_test_install_is_one_pip_call_that_honours_the_index_url():
    """``make test`` installs docvo and its test extras in one pip call (torch first from
    TORCH_INDEX_URL where given), not the runtime and then the extras."""
    lines = _dry_run("TORCH_INDEX_URL=https://example.invalid/whl/cpu", target=".venv/.dev")
    installs = [l for l in lines if " install -q -e " in l]
    assert len(installs) == 1 and installs[0].endswith("install -q -e '.[dev]'"), lines
    torch_line = next(i for i, l in enumerate(lines) if "install -q torch --index-url https://example.invalid/whl/cpu" in l)
    assert torch_line < lines.index(installs[0])
