"""Ownership of folders (issue 37, class 1): docvo replaces or deletes only what it wrote.

The property checked for every case: a command pointed at a folder that holds anything docvo did
not write (a user's files, a dataset, another command's output, a user's ``OUT.old``/``OUT.new``)
or at its own input exits with a user error (status 1, one ``docvo COMMAND: error:`` line naming the
file or folders, no traceback), and every file that was there is still there, byte for byte.  The
commands run in-process (``docvo.cli.main``); a refusal comes before any work, so each case costs
well under a second.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from docvo.cli import main
from docvo.data.run_directory import MANIFEST, owned_output

ROOT = Path(__file__).resolve().parents[2]
RUN = ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--no-progress", "--method", "none", "--lengths", "1",
       "--error-map-frames", "0"]
RENDER = ["render", "--scene", "plane", "--frames", "3", "--size", "32x16", "--mono", "--no-progress"]
STUDY = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1",
         "--no-progress", "--workers", "0"]
DEMO = ["demo", "--frames", "3", "--size", "32x16", "--no-networks", "--no-progress", "--lengths", "1", "--error-map-frames", "0"]


def snapshot(*folders: Path) -> dict[str, bytes | None]:
    """Every file and folder under ``folders``: path -> bytes (None for a folder)."""
    return {str(p): (p.read_bytes() if p.is_file() else None) for f in folders for p in sorted([f, *f.rglob("*")])}


def user_folder(path: Path, **files: str) -> Path:
    """A user's folder: ``notes.txt``, ``mydata/frame.bin`` and ``files`` (name -> text)."""
    (path / "mydata").mkdir(parents=True)
    (path / "notes.txt").write_text("my notes")
    (path / "mydata" / "frame.bin").write_bytes(bytes(range(256)))
    for name, text in files.items():
        (path / name).parent.mkdir(parents=True, exist_ok=True)
        (path / name).write_text(text)
    return path


def refused(argv: list[str], capsys, *fragments: str) -> str:
    """``docvo argv`` exits 1 with one error line holding every fragment, and no traceback."""
    assert main(argv) == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"docvo {argv[0]}: error:"), err
    assert "Traceback" not in err and all(f in lines[0] for f in fragments), err
    return lines[0]


@pytest.fixture
def kitti_folder(tmp_path, write_tiny_sequence) -> Path:
    """A user's KITTI-odometry sequence (images, calib, poses, times; no docvo manifest), with notes."""
    folder = write_tiny_sequence(tmp_path / "kitti")
    (folder / "notes.txt").write_text("where I recorded it")
    return folder


@pytest.fixture
def finished_run(tmp_path, capsys) -> Path:
    out = tmp_path / "res"
    assert main([*RUN, "--out", str(out)]) == 0
    capsys.readouterr()
    return out


def test_run_refuses_a_user_folder_holding_another_tools_metrics_json(tmp_path, capsys):
    out = user_folder(tmp_path / "mine", **{"metrics.json": '{"tool": "other"}'})
    before = snapshot(out)
    refused([*RUN, "--out", str(out)], capsys, str(out), "holds no docvo output", "metrics.json")
    assert snapshot(out) == before


def test_render_refuses_a_users_kitti_folder(kitti_folder, capsys):
    before = snapshot(kitti_folder)
    refused([*RENDER, "--out", str(kitti_folder)], capsys, str(kitti_folder), "holds no docvo output")
    assert snapshot(kitti_folder) == before


def test_demo_refuses_to_render_into_a_users_kitti_folder(kitti_folder, tmp_path, capsys):
    (kitti_folder / "meta.json").unlink()  # a real KITTI folder: the demo does not reuse it, it would render there
    before = snapshot(kitti_folder)
    refused([*DEMO, "--data", str(kitti_folder), "--out", str(tmp_path / "demo")], capsys, str(kitti_folder), "holds no docvo output")
    assert snapshot(kitti_folder) == before


@pytest.mark.parametrize("marker", ["summary.json", "cells/street-seed0.pkl"])
def test_study_refuses_a_user_folder_with_a_summary_json_or_a_cells_folder(tmp_path, capsys, marker):
    out = user_folder(tmp_path / "mine", **{marker: "mine"})
    before = snapshot(out)
    refused([*STUDY, "--out", str(out)], capsys, str(out), "holds no docvo output")
    assert snapshot(out) == before


def test_run_refuses_its_input_render_as_output(tmp_path, write_tiny_sequence, capsys):
    """``run DATA --out DATA`` on a docvo render: refused naming both, not replaced by the run."""
    data = tmp_path / "render"
    with owned_output(data, "render") as target:
        write_tiny_sequence(target)
    before = snapshot(data)
    refused(["run", str(data), "--no-progress", "--lengths", "1", "--out", str(data)], capsys,
            f"the output folder {data} is the input DATA {data}")
    assert snapshot(data) == before


@pytest.mark.parametrize("where", ["inside", "contains"])
def test_run_refuses_an_output_inside_or_around_its_input(kitti_folder, capsys, where):
    out = kitti_folder / "res" if where == "inside" else kitti_folder.parent
    before = snapshot(kitti_folder.parent)
    refused(["run", str(kitti_folder), "--no-progress", "--lengths", "1", "--out", str(out)], capsys,
            "lies inside" if where == "inside" else "contains", str(kitti_folder))
    assert snapshot(kitti_folder.parent) == before


def test_demo_refuses_an_output_equal_to_its_data_folder(tmp_path, capsys):
    data = user_folder(tmp_path / "data")
    before = snapshot(data)
    refused([*DEMO, "--data", str(data), "--out", str(data)], capsys, f"the output folder {data} is the input --data {data}")
    assert snapshot(data) == before


def test_render_refuses_a_finished_run_naming_both_kinds(finished_run, capsys):
    before = snapshot(finished_run)
    refused([*RENDER, "--out", str(finished_run)], capsys, "holds the output of docvo run, not of docvo render")
    assert snapshot(finished_run) == before


def test_a_user_file_added_to_a_finished_run_is_named_and_kept(finished_run, capsys):
    """A rerun may replace the earlier run, but not a file the user put beside it."""
    (finished_run / "my_plot.svg").write_text("<svg/>")
    before = snapshot(finished_run)
    refused([*RUN, "--out", str(finished_run)], capsys, "holds my_plot.svg, which docvo run did not write")
    assert snapshot(finished_run) == before


def test_a_user_file_in_a_stopped_run_is_named_and_kept(tmp_path, capsys):
    """A run that did not complete is cleared on a rerun: only the files its manifest lists."""
    out = tmp_path / "res"
    with pytest.raises(RuntimeError):
        with owned_output(out, "run") as target:
            (target / "trajectory_doc.kitti.txt").write_text("partial")
            raise RuntimeError("stopped")
    (out / "notes.txt").write_text("mine")
    before = snapshot(out)
    refused([*RUN, "--out", str(out)], capsys, "holds notes.txt, which docvo run did not write")
    assert snapshot(out) == before


def test_a_users_res_old_beside_a_docvo_res_is_not_removed(finished_run, capsys):
    old = user_folder(finished_run.with_name("res.old"))
    before = snapshot(old, finished_run)
    refused([*RUN, "--out", str(finished_run)], capsys, f"{old} exists and is not an earlier complete docvo run")
    assert snapshot(old, finished_run) == before


def test_a_users_res_old_without_res_is_not_renamed(tmp_path, capsys):
    old = user_folder(tmp_path / "res.old")
    before = snapshot(old)
    refused([*RUN, "--out", str(tmp_path / "res")], capsys, f"{old} exists and is not an earlier complete docvo run")
    assert snapshot(old) == before and not (tmp_path / "res").exists()


def test_a_users_res_new_beside_a_docvo_res_is_not_removed(finished_run, capsys):
    new = user_folder(finished_run.with_name("res.new"))
    before = snapshot(new, finished_run)
    refused([*RUN, "--out", str(finished_run)], capsys, f"{new} exists and is not a docvo run rerun")
    assert snapshot(new, finished_run) == before


def test_a_render_old_beside_a_run_is_not_taken_for_the_runs(finished_run, tmp_path, capsys):
    """``OUT.old`` is docvo's only when its manifest names this command: a render parked there is refused."""
    old = finished_run.with_name("res.old")
    with owned_output(old, "render") as target:
        (target / "poses.txt").write_text("render")
    before = snapshot(old, finished_run)
    refused([*RUN, "--out", str(finished_run)], capsys, f"{old} exists and is not an earlier complete docvo run")
    assert snapshot(old, finished_run) == before


def campaign(out: Path, cells: dict[str, str], fail: bool = False) -> None:
    """A run of a command that keeps ``cells/``: stores ``cells`` and writes its report."""
    with owned_output(out, "study", keep=("cells",)) as target:
        (target / "cells").mkdir(exist_ok=True)
        for name, text in cells.items():
            (target / "cells" / name).write_text(text)
        if fail:
            raise KeyboardInterrupt
        (target / "summary.json").write_text("{}")


@pytest.mark.parametrize("rerun", ["complete", "stopped", "stopped then complete"])
def test_user_files_and_sub_folders_in_cells_survive_every_rerun(tmp_path, rerun):
    """A kept folder is carried whole: a sub-folder and a user's file in ``cells/`` are there, byte
    for byte, after a complete rerun, a stopped one and the rerun after it."""
    out = tmp_path / "campaign"
    campaign(out, {"a.pkl": "A"})
    (out / "cells" / "mine").mkdir()
    (out / "cells" / "mine" / "notes.txt").write_text("mine")
    (out / "cells" / "README").write_text("my cells")
    before = snapshot(out / "cells")
    for step in rerun.split(" then "):
        if step == "stopped":
            with pytest.raises(KeyboardInterrupt):
                campaign(out, {"b.pkl": "B"}, fail=True)
        else:
            campaign(out, {})
    after = snapshot(out / "cells")
    assert {k: v for k, v in after.items() if k in before} == before
    assert set(after) - set(before) <= {str(out / "cells" / "b.pkl")}
    assert not out.with_name("campaign.old").exists()
    assert out.with_name("campaign.new").exists() == rerun.endswith("stopped")  # a stopped rerun's partial output


def test_two_plug_ins_with_one_module_and_class_name_write_two_trajectories(tmp_path, capsys):
    """``a/m.py:M`` and ``b/m.py:M`` get a file each (a digest of the spec tells them apart), every
    file metrics.json's rows refer to exists, and the built-ins keep their names."""
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        shutil.copy(ROOT / "examples" / "drifting_method.py", tmp_path / folder / "m.py")
    specs = [f"{tmp_path / folder / 'm.py'}:DriftingDOC" for folder in ("a", "b")]
    out = tmp_path / "res"
    assert main([*RUN[:-6], "--method", "none", *specs, "--lengths", "1", "--error-map-frames", "0", "--out", str(out)]) == 0
    capsys.readouterr()
    assert set(json.loads((out / "metrics.json").read_text())["results"]) == {"none", *specs}
    kitti = sorted(p.name for p in out.glob("trajectory_*.kitti.txt"))
    assert len(kitti) == 3 and "trajectory_none.kitti.txt" in kitti
    assert all(name.startswith("trajectory_m_DriftingDOC_") for name in kitti if name != "trajectory_none.kitti.txt")


def test_train_refuses_a_user_folder_and_its_own_data(tmp_path, write_tiny_sequence, capsys):
    """docvo train writes config.json and history.json: a user's folder holding them is refused (not
    overwritten), and so is an output folder equal to a training sequence."""
    data = write_tiny_sequence(tmp_path / "seq")
    out = user_folder(tmp_path / "mine", **{"config.json": "my config", "history.json": "my history"})
    before = snapshot(out, data)
    train = ["train", "--data", str(data), "--steps", "1", "--no-progress"]
    refused([*train, "--out", str(out)], capsys, f"{out} is not empty", "config.json")
    refused([*train, "--out", str(data)], capsys, f"the output folder {data} is the input --data {data}")
    assert snapshot(out, data) == before


def test_a_manifest_lists_what_the_run_wrote_and_two_identical_runs_write_identical_folders(tmp_path, capsys):
    """The manifest is the proof: command, status and exactly the files beside it; no times or pids."""
    folders = [tmp_path / "one", tmp_path / "two"]
    for out in folders:
        assert main([*RUN, "--out", str(out)]) == 0
    capsys.readouterr()
    manifest = json.loads((folders[0] / MANIFEST).read_text())
    assert manifest["command"] == "run" and manifest["status"] == "complete"
    assert manifest["files"] == sorted(p.name for p in folders[0].iterdir() if p.name != MANIFEST)
    assert (folders[0] / MANIFEST).read_bytes() == (folders[1] / MANIFEST).read_bytes()


def test_a_named_sub_run_is_replaced_with_its_parent_and_any_other_docvo_folder_is_foreign(finished_run, capsys):
    """docvo demo's network rows (a sub-run in OUT/networks, named in OUT's manifest) go with OUT's
    rerun; a render the user put into the run's folder is not the run's to delete."""
    from docvo.data.run_directory import sub_run

    with sub_run(finished_run, "networks", "network-rows") as target:
        (target / "network_rows.json").write_text("{}")
    assert main([*RUN, "--out", str(finished_run)]) == 0
    capsys.readouterr()
    assert not (finished_run / "networks").exists()
    with owned_output(finished_run / "seq", "render") as target:
        (target / "poses.txt").write_text("my render")
    before = snapshot(finished_run)
    refused([*RUN, "--out", str(finished_run)], capsys, "holds seq, which docvo run did not write")
    assert snapshot(finished_run) == before


def test_a_users_hidden_tmp_file_in_a_finished_run_is_not_taken_for_a_temporary(finished_run, capsys):
    """Only the atomic writer's own temporaries (``.NAME.XXXXXXXX.tmp``) are docvo's, not any ``.*.tmp``."""
    (finished_run / ".notes.tmp").write_text("mine")
    before = snapshot(finished_run)
    refused([*RUN, "--out", str(finished_run)], capsys, "holds .notes.tmp, which docvo run did not write")
    assert snapshot(finished_run) == before


def test_run_refuses_an_output_holding_its_depth_folder(finished_run, capsys):
    """A depth folder kept in a finished run's folder is an input of the rerun: refused, not replaced."""
    depth = finished_run / "depth"
    depth.mkdir()
    for i in range(3):
        np.save(depth / f"{i:06d}.npy", np.full((16, 32), 2.0, np.float32))
    before = snapshot(finished_run)
    refused([*RUN, "--depth", f"dir:{depth}", "--out", str(finished_run)], capsys, f"contains the input --depth {depth}")
    assert snapshot(finished_run) == before
