"""The shipped networks are package data found from any working directory (issue 33: an installed
docvo looked for them relative to the working directory and found none)."""

import os
import subprocess
import sys
from pathlib import Path

from docvo.networks.config import SHIPPED_CHECKPOINT, SHIPPED_CHECKPOINT_NAME


def test_shipped_checkpoint_is_an_absolute_path_inside_the_package():
    """Property: the path is absolute, lies inside docvo/networks/ and names a file that exists."""
    import docvo.networks

    path = Path(SHIPPED_CHECKPOINT)
    assert path.is_absolute() and path.is_file()
    assert Path(docvo.networks.__file__).resolve().parent in path.parents
    assert SHIPPED_CHECKPOINT_NAME == "docvo.networks:shipped/tiny_street/networks.pt"


def test_shipped_checkpoint_is_found_from_an_empty_folder(tmp_path):
    """Property: a process started in an empty folder finds the same file (the demo's default)."""
    code = "from docvo.networks.config import SHIPPED_CHECKPOINT as p; from pathlib import Path; print(Path(p).is_file(), p)"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": ""}).stdout.split()
    assert out == ["True", SHIPPED_CHECKPOINT]
