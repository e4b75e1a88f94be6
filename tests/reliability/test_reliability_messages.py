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
from docvo.study.cell_store import CellStore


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


STUDY = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1",
         "--no-progress", "--workers", "0", "--seeds", "0-2"]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    """A finished 3-cell basin campaign (plane, seeds 0-2, in this process)."""
    out = tmp_path_factory.mktemp("campaign") / "study"
    assert main([*STUDY, "--out", str(out)]) == 0
    return out


def _edit_result(out: Path, key: str, edit) -> Path:
    """Replace the stored result of cell ``key`` by ``edit(result)`` (its encoded JSON), keeping the
    file well-formed and its digest: the store loads it."""
    import json

    path = out / "cells" / f"{key}.cell.json"
    doc = json.loads(path.read_text())
    doc["result"] = edit(doc["result"])
    path.write_text(json.dumps(doc))
    return path


EDITS = {"records as text": lambda r: {"dict": [["records", "oops"], *r["dict"][1:]]},
         "no records": lambda r: {"dict": r["dict"][1:]},
         "a number": lambda r: 3}


@pytest.mark.parametrize("edit", EDITS, ids=list(EDITS))
def test_a_cell_with_a_wrong_result_layout_is_named_then_recomputed(edit, campaign, tmp_path, capsys) -> None:
    """A well-formed cell file whose result has another layout than the other cells' (it exited 70
    naming no file): ``--report-only`` refuses it naming that file (and no other) and how to
    recompute it; a rerun names it, recomputes it and reports."""
    import shutil

    out = tmp_path / "study"
    shutil.copytree(campaign, out)
    path = _edit_result(out, "plane-seed1", EDITS[edit])
    code, lines, err = run_cli([*STUDY, "--out", str(out), "--report-only"], capsys)
    line = assert_one_error_line(code, lines, err, "study")
    assert str(path) in line and "plane-seed0" not in line and "plane-seed2" not in line
    assert "delete them and rerun without --report-only" in line
    assert main([*STUDY, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"recomputing {path}" in err and "Traceback" not in err
    assert isinstance(CellStore(out / "cells").read("plane-seed1").result["records"], list)
    assert main([*STUDY, "--out", str(out), "--report-only"]) == 0


@pytest.fixture(scope="module")
def trained(tmp_path_factory, write_tiny_sequence) -> tuple[Path, Path]:
    """``(sequence, checkpoint.pt)`` of one training step of the tiny preset on the tiny sequence."""
    root = tmp_path_factory.mktemp("train")
    data = write_tiny_sequence(root / "seq")
    assert main(["train", "--data", str(data), "--out", str(root / "nets"), "--steps", "1", "--batch-size", "1",
                 "--no-progress"]) == 0
    return data, root / "nets" / "checkpoint.pt"


def _first_weight(state: dict) -> str:
    return next(iter(state))


CHECKPOINT_EDITS = {
    "no train_config": (lambda ck: ck.pop("train_config"), ["entry 'train_config' is missing"]),
    "train_config a list": (lambda ck: ck.update(train_config=[1, 2]), ["entry 'train_config' is a list, not a dict"]),
    "misshapen weight": (lambda ck: ck["depth_state"].update({_first_weight(ck["depth_state"]): __import__("torch").zeros(3)}),
                         ["size mismatch for encoder."]),
}


@pytest.mark.parametrize("edit", CHECKPOINT_EDITS, ids=list(CHECKPOINT_EDITS))
def test_resume_from_a_damaged_checkpoint_names_the_file_and_entry(edit, trained, tmp_path, capsys) -> None:
    """``train --resume`` from a checkpoint with a missing or mistyped ``train_config`` (it exited 70
    with a KeyError or AttributeError) or a misshapen weight (the line said only that a state dict
    failed): one line naming the file and the entry or weight."""
    import shutil

    import torch

    data, checkpoint = trained
    out = tmp_path / "nets"
    shutil.copytree(checkpoint.parent, out)
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    change, fragments = CHECKPOINT_EDITS[edit]
    change(ck)
    torch.save(ck, out / "checkpoint.pt")
    code, lines, err = run_cli(["train", "--data", str(data), "--out", str(out), "--resume", "--steps", "1", "--batch-size", "1",
                                "--no-progress"], capsys)
    line = assert_one_error_line(code, lines, err, "train")
    assert str(out / "checkpoint.pt") in line and all(f in line for f in fragments), line


def test_resume_with_other_settings_names_both_values(trained, tmp_path, capsys) -> None:
    """``train --resume --steps 2`` over a checkpoint trained for 1 step: the line names the field
    with the checkpoint's value and this one's (it named only the field) and says what to do."""
    import shutil

    data, checkpoint = trained
    out = tmp_path / "nets"
    shutil.copytree(checkpoint.parent, out)
    code, lines, err = run_cli(["train", "--data", str(data), "--out", str(out), "--resume", "--steps", "2", "--batch-size", "1",
                                "--no-progress"], capsys)
    line = assert_one_error_line(code, lines, err, "train")
    assert "steps 1 there, 2 here" in line and "resume with the values it was trained with" in line, line
