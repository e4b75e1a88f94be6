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


def _frame_edits() -> dict:
    """KITTI-layout damage to the tiny 3-frame sequence (000000..000002.png): (edit, fragments the line names)."""
    def remove(s: Path, name: str) -> None:
        (s / "image_2" / name).unlink()

    def copy(s: Path, name: str, to: str) -> None:
        (s / "image_2" / to).write_bytes((s / "image_2" / name).read_bytes())

    return {
        # it said "3 poses for 2 images", naming no frame
        "frame 1 missing": (lambda s: remove(s, "000001.png"), ["after 000000.png comes 000002.png, frame 000001.png is missing"]),
        "frame 1 a folder": (lambda s: (remove(s, "000001.png"), (s / "image_2" / "000001.png").mkdir()),
                             ["frame 000001.png is missing (or not a file)"]),
        # it said "3 poses for 4 images", naming no image
        "a stray numbered image": (lambda s: copy(s, "000001.png", "000009.png"),
                                   ["after 000002.png comes 000009.png", "move the stray images out of image_2/"]),
        # it ran (exit 0) pairing the copy with frame 2's pose and frame 2 with none
        "a copy in place of frame 1": (lambda s: (copy(s, "000001.png", "copy of 000001.png"), remove(s, "000001.png")),
                                       ["'copy of 000001.png' is not named as a frame", "move it out of image_2/"]),
        # it said "3 poses for 4 images"
        "a renamed copy beside the frames": (lambda s: copy(s, "000001.png", "000001 (1).png"),
                                             ["'000001 (1).png' is not named as a frame"]),
    }


FRAME_EDITS = _frame_edits()


@pytest.mark.parametrize("edit", FRAME_EDITS, ids=list(FRAME_EDITS))
def test_a_missing_or_stray_frame_is_named(edit, write_tiny_sequence, tmp_path, capsys) -> None:
    """``docvo run`` on a KITTI-layout folder with a frame missing or an image that is not a frame:
    one line naming the image folder and the frame or file, and the fix; no output folder."""
    data = write_tiny_sequence(tmp_path / "seq")
    change, fragments = FRAME_EDITS[edit]
    change(data)
    code, lines, err = run_cli(["run", str(data), "--method", "none", "--no-progress", "--lengths", "1",
                                "--out", str(tmp_path / "out")], capsys)
    line = assert_one_error_line(code, lines, err, "run")
    assert str(data / "image_2") in line and all(f in line for f in fragments), line
    assert not (tmp_path / "out").exists()


def test_a_short_poses_file_names_the_images_it_pairs_with(write_tiny_sequence, tmp_path, capsys) -> None:
    """A poses.txt a line short: the line names the file, the images (first..last, their folder) and
    the rule (it said only "2 poses for 3 images")."""
    data = write_tiny_sequence(tmp_path / "seq")
    poses = data / "poses.txt"
    poses.write_text("".join(poses.read_text().splitlines(keepends=True)[:2]))
    code, lines, err = run_cli(["run", str(data), "--method", "none", "--no-progress", "--lengths", "1",
                                "--out", str(tmp_path / "out")], capsys)
    line = assert_one_error_line(code, lines, err, "run")
    assert f"{poses}: 2 poses for the 3 images 000000.png..000002.png in {data / 'image_2'}" in line
    assert "one pose a line, a line per image" in line


@pytest.fixture(scope="module")
def euroc_dir(tmp_path_factory) -> Path:
    """A 4-frame EuRoC MAV sequence of the analytic corridor (no GL)."""
    from docvo.synthetic.corridor import corridor_sequence
    from docvo.testing.dataset_layouts import write_euroc

    root = tmp_path_factory.mktemp("euroc") / "MH_00"
    write_euroc(corridor_sequence(4, (24, 16), seed=0), root)
    return root


#: sensor.yaml edits (text -> text) and what the line must name; each said a Python error instead
#: ("KeyError: 'intrinsics'", "not enough values to unpack", "cannot reshape array", "'list' object
#: has no attribute 'get'") or named no file ("the sequence's K: focal lengths fx, fy must be positive").
SENSOR_EDITS = {
    "no intrinsics": (lambda t: "\n".join(l for l in t.splitlines() if not l.startswith("intrinsics")),
                      "no 'intrinsics' entry (expected 4 numbers [fu, fv, cu, cv] in pixels)"),
    "two intrinsics": (lambda t: "\n".join("intrinsics: [1, 2]" if l.startswith("intrinsics") else l for l in t.splitlines()),
                       "'intrinsics' must be 4 numbers [fu, fv, cu, cv] in pixels, got [1, 2]"),
    "negative focal length": (lambda t: "\n".join("intrinsics: [-20, 20, 11.5, 7.5]" if l.startswith("intrinsics") else l
                                                  for l in t.splitlines()),
                              "must have focal lengths fu, fv > 0, got -20, 20"),
    "T_BS of 3 numbers": (lambda t: "\n".join("  data: [1, 0, 0]" if l.startswith("  data:") else l for l in t.splitlines()),
                          "'T_BS: data' must be 16 numbers"),
    "a list": (lambda t: "[1, 2]\n", "expected a mapping of entries"),
}


@pytest.mark.parametrize("edit", SENSOR_EDITS, ids=list(SENSOR_EDITS))
def test_a_bad_sensor_yaml_names_the_file_and_entry(edit, euroc_dir, tmp_path, capsys) -> None:
    """A EuRoC ``sensor.yaml`` with a missing or malformed entry: one line naming the file, the entry
    and what it must be, in words rather than a Python error."""
    import shutil

    data = tmp_path / "MH_00"
    shutil.copytree(euroc_dir, data)
    sensor = data / "mav0" / "cam0" / "sensor.yaml"
    change, fragment = SENSOR_EDITS[edit]
    sensor.write_text(change(sensor.read_text()))
    code, lines, err = run_cli(["run", str(data), "--method", "none", "--no-progress", "--lengths", "1",
                                "--out", str(tmp_path / "out")], capsys)
    line = assert_one_error_line(code, lines, err, "run")
    assert line.startswith(f"docvo run: error: {sensor}: ") and fragment in line, line


def test_an_analytic_run_of_absurd_length_is_refused_at_once(tmp_path, capsys) -> None:
    """``run analytic --frames 10**12``: refused before the corridor's trajectory is built, one line
    naming --frames and the memory it needs (the trajectory was allocated first: at 10**9 frames it
    filled memory for minutes; at 10**12 numpy's own error)."""
    import time

    started = time.monotonic()
    code, lines, err = run_cli(["run", "analytic", "--frames", str(10**12), "--method", "none", "--no-progress",
                                "--out", str(tmp_path / "out")], capsys)
    line = assert_one_error_line(code, lines, err, "run")
    assert f"frames={10**12} needs at least" in line and line.endswith("(--frames)"), line
    assert time.monotonic() - started < 10 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["-5", "0"])
def test_a_study_with_no_sequence_frames_is_refused(value, tmp_path, capsys) -> None:
    """``--sequence-frames`` below 1 (it ran, exit 0, with the value recorded in the settings): the
    parser refuses it naming the flag."""
    code, lines, err = run_cli([*STUDY, "--sequence-frames", value, "--out", str(tmp_path / "out")], capsys)
    line = assert_one_error_line(code, lines, err, "study", status=2)
    assert f"argument --sequence-frames: expected an integer >= 1, got '{value}'" in line
    assert not (tmp_path / "out").exists()
