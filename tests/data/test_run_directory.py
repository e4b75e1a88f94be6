"""One run per output folder (docvo.data.run_directory): a rerun replaces the earlier run whole and
only once it is complete; a run that stops is marked; a folder docvo did not write is refused."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from docvo.cli import main
from docvo.data.run_directory import MANIFEST, OutputFolderError, owned_output


def status(folder) -> str:
    return json.loads((folder / MANIFEST).read_text())["status"]


def write_run(out, files: dict[str, str], fail: BaseException | None = None) -> None:
    with owned_output(out, "run", ("metrics.json",)) as target:
        for name, text in files.items():
            (target / name).write_text(text)
        if fail is not None:
            raise fail


def test_a_rerun_leaves_none_of_the_earlier_runs_files(tmp_path):
    out = tmp_path / "out"
    write_run(out, {"metrics.json": "1", "trajectory_doc.txt": "a", "trajectory_doc+.txt": "b"})
    write_run(out, {"metrics.json": "2", "trajectory_doc.txt": "c"})
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "metrics.json", "trajectory_doc.txt"]
    assert (out / "metrics.json").read_text() == "2" and status(out) == "complete"
    assert not (tmp_path / "out.new").exists() and not (tmp_path / "out.old").exists()


@pytest.mark.parametrize("stop", [KeyboardInterrupt(), RuntimeError("boom")])
def test_a_rerun_that_stops_leaves_the_complete_earlier_run_untouched(tmp_path, stop):
    """Ctrl-C (or a crash) during a rerun into a finished folder: the earlier run is exactly as it
    was, the partial new run is beside it in OUT.new and marked, and the error says where it is."""
    out = tmp_path / "out"
    write_run(out, {"metrics.json": "1", "trajectory_doc.txt": "complete"})
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(type(stop)) as info:
        write_run(out, {"trajectory_doc.txt": "partial"}, fail=stop)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    new = tmp_path / "out.new"
    assert (new / "trajectory_doc.txt").read_text() == "partial"
    assert status(new) == ("interrupted" if isinstance(stop, KeyboardInterrupt) else "failed")
    assert f"{out} is unchanged; the partial new run is in {new}" in info.value.__notes__
    write_run(out, {"metrics.json": "3"})  # the next rerun clears the partial one and completes
    assert not new.exists() and (out / "metrics.json").read_text() == "3" and not (out / "trajectory_doc.txt").exists()


def test_a_first_run_that_stops_is_marked_and_a_rerun_replaces_it(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        write_run(out, {"trajectory_doc.txt": "partial"}, fail=KeyboardInterrupt())
    assert status(out) == "interrupted" and (out / "trajectory_doc.txt").exists()
    write_run(out, {"metrics.json": "1"})
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "metrics.json"] and status(out) == "complete"


def test_a_folder_docvo_did_not_write_is_refused_and_untouched(tmp_path):
    out = tmp_path / "home"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(OutputFolderError, match="is not empty and holds no docvo output"):
        write_run(out, {"metrics.json": "1"})
    assert [p.name for p in out.iterdir()] == ["thesis.tex"]


def test_a_folder_from_before_manifests_is_refused_and_untouched(tmp_path):
    """A folder without a manifest is not adopted by its files any more, even the command's own
    signature file: refused, the message names that file, nothing is touched."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text("old")
    (out / "trajectory_doc+.txt").write_text("old")
    with pytest.raises(OutputFolderError, match=r"no \.docvo-run\.json\) \(its metrics\.json may be a docvo run's from before"):
        write_run(out, {"metrics.json": "new"})
    assert {p.name: p.read_text() for p in out.iterdir()} == {"metrics.json": "old", "trajectory_doc+.txt": "old"}


@pytest.mark.parametrize("killed_after", ["first rename", "second rename"])
def test_a_swap_killed_half_way_is_finished_or_undone_by_the_next_run(tmp_path, killed_after):
    """SIGKILL between the renames of a swap: the next run restores the earlier run or finishes the
    deletion, and never loses the complete run."""
    out, new, old = tmp_path / "out", tmp_path / "out.new", tmp_path / "out.old"
    write_run(out, {"metrics.json": "1"})
    write_run(out, {"metrics.json": "2"})  # a normal swap, then stage its half-done states by hand
    if killed_after == "first rename":      # OUT -> OUT.old done, OUT.new -> OUT not
        out.rename(old)
        new.mkdir()
        (new / MANIFEST).write_text(json.dumps({"command": "run", "status": "complete", "keep": [], "files": []}))
    else:                                   # both renames done, OUT.old not deleted
        shutil.copytree(out, old)
    write_run(out, {"metrics.json": "3"})
    assert (out / "metrics.json").read_text() == "3" and not old.exists() and not new.exists()


def write_campaign(out, cells: dict[str, str], report: str, fail: BaseException | None = None) -> None:
    """A run that keeps its ``cells`` store: adds ``cells`` to it and writes ``report``."""
    with owned_output(out, "study", ("summary.json",), keep=("cells",)) as target:
        (target / "cells").mkdir(exist_ok=True)
        for name, text in cells.items():
            (target / "cells" / name).write_text(text)
        if fail is not None:
            (target / "partial.png").write_text("partial")
            raise fail
        (target / report).write_text("report")


def test_kept_files_are_carried_into_a_rerun_and_the_earlier_run_is_not_written_through_them(tmp_path):
    """A rerun starts with the earlier run's kept files (hard links), replaces the rest, and a kept
    file it rewrites by renaming (as the cell store does) leaves the earlier run's copy as it was."""
    out = tmp_path / "out"
    write_campaign(out, {"a.pkl": "A", "b.pkl": "B"}, "seed1.csv")
    with owned_output(out, "study", ("summary.json",), keep=("cells",)) as target:
        assert target.name == "out.new" and sorted(p.name for p in (target / "cells").iterdir()) == ["a.pkl", "b.pkl"]
        tmp = target / "cells" / "a.tmp"
        tmp.write_text("A2")
        tmp.replace(target / "cells" / "a.pkl")
        assert (out / "cells" / "a.pkl").read_text() == "A"   # the complete run is untouched until the swap
        (target / "seed0.csv").write_text("report")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "cells", "seed0.csv"]
    assert {p.name: p.read_text() for p in (out / "cells").iterdir()} == {"a.pkl": "A2", "b.pkl": "B"}


@pytest.mark.parametrize("earlier", ["complete", "none"])
def test_kept_files_a_stopped_run_finished_survive_it(tmp_path, earlier):
    """Ctrl-C in a campaign: the cells it finished are still there for the next run, whether it was
    a rerun beside a complete run (moved back into OUT) or a first run (kept when OUT is cleared);
    the rest of the stopped run is gone."""
    out = tmp_path / "out"
    if earlier == "complete":
        write_campaign(out, {"a.pkl": "A"}, "summary.json")
    with pytest.raises(KeyboardInterrupt):
        write_campaign(out, {"b.pkl": "B"}, "summary.json", fail=KeyboardInterrupt())
    assert (out if earlier == "none" else tmp_path / "out.new").joinpath("partial.png").exists()
    with owned_output(out, "study", ("summary.json",), keep=("cells",)) as target:
        assert sorted(p.name for p in (target / "cells").iterdir()) == (["a.pkl", "b.pkl"] if earlier == "complete" else ["b.pkl"])
        assert not (target / "partial.png").exists()
    assert not (tmp_path / "out.new").exists()


def test_a_rerun_whose_earlier_folder_was_removed_continues_from_it(tmp_path):
    """OUT deleted by hand while OUT.new holds a stopped rerun: its kept files are not thrown away."""
    out = tmp_path / "out"
    write_campaign(out, {"a.pkl": "A"}, "summary.json")
    with pytest.raises(KeyboardInterrupt):
        write_campaign(out, {"b.pkl": "B"}, "summary.json", fail=KeyboardInterrupt())
    shutil.rmtree(out)
    write_campaign(out, {}, "summary.json")
    assert sorted(p.name for p in (out / "cells").iterdir()) == ["a.pkl", "b.pkl"]
    assert not (tmp_path / "out.new").exists()


def test_a_folder_named_through_dot_dot_is_the_folder_it_names(tmp_path):
    """``--out run/sub/..`` is ``run``: the rerun goes beside ``run`` (a ``..`` has no name to
    put ``.new`` after) and replaces it."""
    write_run(tmp_path / "run", {"metrics.json": "1"})
    write_run(tmp_path / "run" / "sub" / "..", {"metrics.json": "2"})
    assert (tmp_path / "run" / "metrics.json").read_text() == "2" and not (tmp_path / "run.new").exists()
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [MANIFEST, "metrics.json"]


def test_a_file_in_place_of_the_folder_is_refused(tmp_path):
    (tmp_path / "out").write_text("x")
    with pytest.raises(OutputFolderError, match="is a file"):
        write_run(tmp_path / "out", {})


RUN = ["run", "analytic", "--frames", "4", "--working-size", "32x16", "--no-progress", "--lengths", "1", "--error-map-frames", "0"]


def test_docvo_run_again_with_fewer_methods_keeps_no_old_trajectory(tmp_path, capsys, one_torch_thread):
    """The issue's case: a rerun with fewer methods left the old DOC+ trajectory beside a
    metrics.json listing only the new methods."""
    out = tmp_path / "run"
    assert main([*RUN, "--method", "none", "doc", "doc+", "--iterations", "2", "--out", str(out)]) == 0
    assert (out / "trajectory_doc_plus.kitti.txt").exists()
    assert main([*RUN, "--method", "none", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["results"]) == {"none"}
    assert sorted(p.name for p in out.glob("trajectory_*")) == ["trajectory_none.kitti.txt", "trajectory_none.tum.txt"]


@pytest.mark.gl
def test_docvo_render_again_with_fewer_frames_gives_a_loadable_folder(tmp_path, capsys):
    """The issue's case: 4 frames rendered into a folder of 8 left 8 images and 4 poses, and the
    folder could no longer be loaded."""
    from docvo.data.layouts import open_sequence

    out = tmp_path / "r"
    for frames in (8, 4):
        assert main(["render", "--scene", "plane", "--frames", str(frames), "--size", "32x16", "--mono", "--no-progress",
                     "--out", str(out)]) == 0
    seq = open_sequence(out)
    assert len(seq) == 4 and len(list((out / "image_2").iterdir())) == 4 and np.asarray(seq.poses).shape == (4, 4, 4)


@pytest.mark.parametrize("bad", [["--param", "n_moving_cars=1000000000"], ["--param", "speed=fast"], ["--param", "tree_spacing=0.001"]])
def test_docvo_render_refuses_bad_arguments_before_touching_the_output_folder(tmp_path, capsys, bad):
    """A scene parameter the renderer refuses is refused before the output folder is
    created: no "failed" run is left behind (and no GL context is needed to say so)."""
    out = tmp_path / "r"
    assert main(["render", "--scene", "street", "--frames", "4", "--size", "32x16", "--no-progress", *bad, "--out", str(out)]) != 0
    assert not out.exists() and "docvo render:" in capsys.readouterr().err


def test_a_killed_run_names_what_it_wrote_and_only_that_is_cleared(tmp_path):
    """A run killed without a chance to clean up (os._exit, as SIGKILL) leaves its journal: it lists
    every file the run created, before the file appeared, so the rerun clears exactly those; a file
    the user added after the kill is named and kept."""
    import subprocess
    import sys

    out = tmp_path / "out"
    code = ("import os, sys\n"
            "from pathlib import Path\n"
            "from docvo.data.atomic import write_bytes_atomic\n"
            "from docvo.data.run_directory import owned_output\n"
            "with owned_output(sys.argv[1], 'run') as target:\n"
            "    write_bytes_atomic(target / 'trajectory_doc.kitti.txt', b'1')\n"
            "    (target / 'maps').mkdir()\n"
            "    (target / 'maps' / 'a.ply').write_bytes(b'2')\n"
            "    os._exit(9)\n")
    assert subprocess.run([sys.executable, "-c", code, str(out)]).returncode == 9
    assert status(out) == "incomplete"
    assert sorted((out / ".docvo-run.journal").read_text().splitlines()) == ["maps/", "maps/a.ply", "trajectory_doc.kitti.txt"]
    (out / "mine.txt").write_text("mine")
    with pytest.raises(OutputFolderError, match="holds mine.txt, which docvo run did not write"):
        write_run(out, {"metrics.json": "1"})
    (out / "mine.txt").unlink()
    write_run(out, {"metrics.json": "1"})
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "metrics.json"]
    assert json.loads((out / MANIFEST).read_text())["files"] == ["metrics.json"]
