"""The campaign's cells: what makes a stored cell stale (the digest of the sources cells run
changes with any computing file, not with a presentation-only one), cell inputs that ignore the
campaign's other cells, and scenes checked before any cell runs."""

from dataclasses import replace

from docvo.study.campaign import PRESENTATION_SOURCES, campaign_cells, cell_settings, code_digest, preset_module, source_digest
from docvo.study.presets.settings import PresetSettings


def tree(root, files):
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_source_digest_follows_computing_files_and_ignores_presentation(tmp_path):
    root = tree(tmp_path / "pkg", {"core.py": "x = 1\n", "study/report.py": "y = 1\n"})
    base = source_digest({"pkg": root}, ("pkg/study/report.py",))
    (root / "study" / "report.py").write_text("y = 2\n")
    assert source_digest({"pkg": root}, ("pkg/study/report.py",)) == base
    (root / "core.py").write_text("x = 2\n")
    assert source_digest({"pkg": root}, ("pkg/study/report.py",)) != base
    (root / "core.py").write_text("x = 1\n")
    (root / "new.py").write_text("")
    assert source_digest({"pkg": root}, ("pkg/study/report.py",)) != base  # a new file counts too


def test_the_code_digest_is_stable_and_excludes_only_presentation_modules():
    assert code_digest() == code_digest() and len(code_digest()) == 16
    assert not any(p.startswith(("docvo/correction", "docvo/geometry", "docvo/study/presets", "docvo/study/trials", "sim/"))
                   for p in PRESENTATION_SOURCES)


def test_cell_settings_forget_the_other_cells():
    """Adding seeds or scenes to a campaign changes none of its existing cells' inputs."""
    a = PresetSettings(seeds=(0, 1), scenes=("street",), progress=True)
    b = replace(a, seeds=(0, 1, 2, 3), scenes=("street", "room"), progress=False)
    assert cell_settings(a) == cell_settings(b)
    cells = campaign_cells(preset_module("basin"), b)
    assert [c.key for c in cells] == ["street-seed0", "street-seed1", "street-seed2", "street-seed3",
                                      "room-seed0", "room-seed1", "room-seed2", "room-seed3"]


def test_unknown_scenes_and_parameters_are_refused_before_any_cell_runs():
    import pytest

    from docvo.study.presets.settings import StudyScene

    with pytest.raises(ValueError, match="unknown scene 'moon'; available scenes: boxes, plane, room, street"):
        campaign_cells(preset_module("basin"), PresetSettings(scenes=("street", "moon")))
    with pytest.raises(ValueError, match="scene 'street' has no parameter"):
        campaign_cells(preset_module("basin"), PresetSettings(scene=StudyScene(scene_params={"n_wings": 2})))
