"""Tracebacks and unclear messages of the red-team (issue 37, classes 5 and 6), through the command
line in this process (``docvo.cli.main``): each input below exits with a user error (1, or 2 for an
argument the parser refuses), prints one line ``docvo COMMAND: error: ...`` and no traceback, and the
line names what is wrong (the flag, the file or the frame) and a fix that docvo's own limits accept.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from docvo.cli import main
from docvo.cli.options import MAX_RENDER_SIDE, render_size


def run_cli(argv: list[str], capsys) -> tuple[int, list[str], str]:
    """``(exit status, non-empty stderr lines, stderr)`` of ``docvo ARGV`` run here."""
    try:
        code = main(argv)
    except SystemExit as e:  # the parser exits; every other error comes back as a status
        code = e.code
    err = capsys.readouterr().err
    return code, [line for line in err.splitlines() if line.strip()], err


def assert_one_error_line(code: int, lines: list[str], err: str, command: str, status: int = 1) -> str:
    """The run failed with ``status`` and exactly one line ``docvo COMMAND: error: ...``, no traceback;
    returns the line."""
    assert code == status, err
    assert len(lines) == 1 and lines[0].startswith(f"docvo {command}: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("argv", [["render", "--scene", "plane", "--frames", "2", "--size", "100000x100000"],
                                  ["render", "--scene", "plane", "--frames", "2", "--size", "20000x16"],
                                  ["demo", "--size", "16x17000"],
                                  ["study", "--preset", "basin", "--scene", "plane", "--frames", "4", "--pairs", "2",
                                   "--trials", "1", "--workers", "0", "--no-progress", "--size", "20000x16"]])
def test_an_oversized_render_is_refused_naming_the_limit(argv, tmp_path, capsys, monkeypatch) -> None:
    """A size OpenGL cannot draw (it failed deep in the renderer with an OpenGL TypeError, exit 70) is
    refused by the parser naming --size, the limit, and a size of the same shape that the parser
    accepts; nothing is written."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    code, lines, err = run_cli([*argv, "--out" if argv[0] != "demo" else "--data", str(out)], capsys)
    line = assert_one_error_line(code, lines, err, argv[0], status=2)
    assert "argument --size: " in line and f"each side at most {MAX_RENDER_SIDE} pixels" in line
    suggested = line.split("e.g. ")[1].split()[0]
    w, h = render_size(suggested)
    assert max(w, h) == MAX_RENDER_SIDE
    assert not out.exists()
