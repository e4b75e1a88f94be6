"""The campaign (docvo.study.campaign): cell inputs that ignore the campaign's other cells, scenes
checked before any cell runs; a stored cell reused exactly while the code its cell module's import
closure holds is unchanged (a report edit keeps every cell, a correction edit recomputes them);
``report_campaign`` (``docvo study --report-only``) redraws a normal run's reports byte for byte
from the stored cells, and refuses cells that are missing or were stored for other settings."""

import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from docvo.study import campaign
from docvo.study.campaign import CELLS_DIR, campaign_cells, cell_settings, check_scenes, report_campaign, run_campaign, summary_lines
from docvo.study.cell_store import CellStore
from docvo.study.execution import Execution
from docvo.study.import_closure import package_roots
from docvo.study.settings import PresetSettings, StudyScene

#: A toy campaign: two plane cells, one pair each, one trial per magnitude.
TOY = PresetSettings(scene=StudyScene(scene="plane", frames=4, size=(32, 16), pair_frames=(2,)), scenes=("plane",), seeds=(0, 1),
                     trials=1, progress=False)
HERE = Execution(workers=0, progress=False)


def test_cell_settings_forget_the_other_cells():
    """Adding seeds or scenes to a campaign changes none of its existing cells' inputs."""
    a = PresetSettings(seeds=(0, 1), scenes=("street",), progress=True)
    b = replace(a, seeds=(0, 1, 2, 3), scenes=("street", "room"), progress=False)
    assert cell_settings(a) == cell_settings(b)
    cells = campaign_cells("basin", b)
    assert [c.key for c in cells] == ["street-seed0", "street-seed1", "street-seed2", "street-seed3",
                                      "room-seed0", "room-seed1", "room-seed2", "room-seed3"]


def test_unknown_scenes_and_parameters_are_refused_before_any_cell_runs(tmp_path):
    with pytest.raises(ValueError, match="unknown scene 'moon'; available scenes: boxes, plane, room, street"):
        check_scenes(campaign_cells("basin", PresetSettings(scenes=("street", "moon"))))
    with pytest.raises(ValueError, match="scene 'street' has no parameter"):
        run_campaign("basin", tmp_path / "out", PresetSettings(scene=StudyScene(scene_params={"n_wings": 2})), HERE)
    assert not (tmp_path / "out" / CELLS_DIR).exists()


def report_files(out: Path) -> dict[str, bytes]:
    """Every file of a campaign's folder but its cells, by relative path."""
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file() and CELLS_DIR not in p.parts}


@pytest.mark.gl
def test_a_report_edit_keeps_every_cell_and_a_correction_edit_recomputes(tmp_path, monkeypatch, capsys):
    """The cell digest reads docvo and sim from a copy (edited there, as a user edits the tree): a
    comment in any report module leaves ``N of N reused``; one in correction/refine.py recomputes."""
    for name, root in package_roots().items():
        shutil.copytree(root, tmp_path / "src" / name, ignore=shutil.ignore_patterns("__pycache__"))
    copies = {name: tmp_path / "src" / name for name in package_roots()}
    monkeypatch.setattr("docvo.study.import_closure.package_roots", lambda packages=(): copies)
    out = tmp_path / "basin"
    first = run_campaign("basin", out, TOY, HERE)
    assert "reused" not in capsys.readouterr().err
    reports = report_files(out)
    for report in ("docvo/study/presets/basin/report.py", "docvo/study/report.py", "docvo/study/sequence_report.py",
                   "docvo/study/tables.py", "docvo/study/verdicts.py", "docvo/study/intervals.py", "docvo/viz/study_plots.py"):
        with open(tmp_path / "src" / report, "a") as f:
            f.write("# a comment\n")
    assert run_campaign("basin", out, TOY, HERE) == first
    assert "basin cells: 2 of 2 reused" in capsys.readouterr().err
    assert report_files(out) == reports
    with open(tmp_path / "src" / "docvo" / "correction" / "refine.py", "a") as f:
        f.write("# a comment\n")
    stored = (out / CELLS_DIR / "plane-seed0.cell.json").read_bytes()
    run_campaign("basin", out, TOY, HERE)
    assert "reused" not in capsys.readouterr().err
    assert (out / CELLS_DIR / "plane-seed0.cell.json").read_bytes() != stored  # stored again, under the new digest


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    """A normal toy run of basin: its folder and its report files."""
    out = tmp_path_factory.mktemp("study") / "basin"
    doc = run_campaign("basin", out, TOY, HERE)
    return out, doc, report_files(out)


@pytest.mark.gl
def test_report_only_reproduces_a_normal_run_byte_for_byte(toy_run, tmp_path, capsys):
    out, doc, reports = toy_run
    copy = tmp_path / "basin"
    shutil.copytree(out, copy)
    for name in reports:
        if name != ".docvo-run.json":  # the folder stays a campaign's; nothing of its earlier report is read
            (copy / name).unlink()
    again = report_campaign("basin", copy, TOY)
    assert report_files(copy) == reports and again == doc
    assert summary_lines("basin", again) == summary_lines("basin", doc)
    assert capsys.readouterr().err == ""  # same code, same settings: nothing to say


@pytest.mark.gl
def test_report_only_lists_missing_cells_and_refuses_other_settings(toy_run, tmp_path):
    out, _, _ = toy_run
    copy = tmp_path / "basin"
    shutil.copytree(out, copy)
    with pytest.raises(ValueError, match=r"2 of 4 cells are not stored in .*: plane-seed2, plane-seed3"):
        report_campaign("basin", copy, replace(TOY, seeds=(0, 1, 2, 3)))
    with pytest.raises(ValueError, match=r"2 stored cells were computed for other settings .*: plane-seed0, plane-seed1"):
        report_campaign("basin", copy, replace(TOY, trials=2))
    with pytest.raises(ValueError, match="no stored cells in"):
        report_campaign("basin", tmp_path / "empty", TOY)


@pytest.mark.gl
def test_report_only_says_when_cells_were_computed_by_other_code(toy_run, tmp_path, monkeypatch, capsys):
    out, _, reports = toy_run
    copy = tmp_path / "basin"
    shutil.copytree(out, copy)
    monkeypatch.setattr(campaign, "cell_code_digest", lambda package: "other code")
    report_campaign("basin", copy, TOY)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2 of 2 stored cells were computed by other code than this" in err[0]
    assert report_files(copy) == reports


@pytest.mark.gl
def test_report_only_reads_cells_stored_without_provenance(toy_run, tmp_path, capsys):
    """Cells stored without provenance (None) are reported, with a note that their provenance was
    not recorded."""
    out, _, reports = toy_run
    copy = tmp_path / "basin"
    shutil.copytree(out, copy)
    store = CellStore(copy / CELLS_DIR)
    for key in store.keys():
        store.save(key, "from older code", store.read(key).result)
    report_campaign("basin", copy, TOY)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2 of 2 stored cells do not record their provenance" in err[0]
    assert report_files(copy) == reports
