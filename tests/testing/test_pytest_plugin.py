"""The docvo pytest plugin (docvo.testing.pytest_plugin): ``--docvo-method`` names the method of the
``docvo_method`` fixture (``doc`` by default), and ``docvo_render_cache`` is the render cache's
directory. Its property suite end to end is in ``test_method_suite.py``."""

import os
import subprocess
import sys

PROBE = '''
def test_probe(docvo_method, docvo_render_cache):
    print("METHOD", docvo_method.name, docvo_method.kind, "CACHE", docvo_render_cache)
'''


def probe(tmp_path, *options):
    """Run one test that prints the plugin's fixtures, in a pytest of its own with the plugin loaded once."""
    (tmp_path / "test_probe.py").write_text(PROBE)
    env = {**os.environ, "DOCVO_RENDER_CACHE": str(tmp_path / "cache"), "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", "-p", "no:randomly", "-p", "no:docvo",
           "-p", "docvo.testing.pytest_plugin", "-n", "0", "test_probe.py", *options]
    run = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    return next(line for line in run.stdout.splitlines() if "METHOD" in line).split()


def test_docvo_method_is_the_option_s_and_doc_by_default(tmp_path):
    """Without the option the fixture is DOC; ``--docvo-method gauss-newton`` gives that method; the
    cache fixture is the directory ``DOCVO_RENDER_CACHE`` names."""
    assert probe(tmp_path) == ["METHOD", "doc", "pair", "CACHE", str(tmp_path / "cache")]
    assert probe(tmp_path, "--docvo-method", "gauss-newton")[1] == "gauss-newton"
