"""Preset settings (docvo.study.settings): a campaign's cells are its scenes times its seeds, the
template's scene parameters go to its own scene only, sizes that make no campaign are refused, and
the record written into a preset's JSON is plain lists and numbers."""

import json

import pytest

from docvo.study.settings import PresetSettings, StudyScene, settings_record


def test_cells_are_scenes_times_seeds_with_the_templates_parameters_on_its_scene_only():
    """Scene-major order; ``scenes=None`` takes the preset's default; the template's ``scene_params``
    belong to the template's scene; a cell's key names scene and seed."""
    s = PresetSettings(scene=StudyScene(scene="street", scene_params={"n_moving_cars": 2}), scenes=("street", "room"), seeds=(0, 3))
    cells = s.cells(("plane",))
    assert [c.key for c in cells] == ["street-seed0", "street-seed3", "room-seed0", "room-seed3"]
    assert [c.scene_params for c in cells] == [{"n_moving_cars": 2}] * 2 + [{}] * 2
    assert [c.key for c in PresetSettings().cells(("plane",), seeds=(100,))] == ["plane-seed100"]


@pytest.mark.parametrize("changes, message", [
    ({"seeds": ()}, "need at least one seed"),
    ({"scenes": ()}, "need at least one scene"),
    ({"seeds": (1, 1)}, "seeds repeats a seed"),
    ({"trials": 0}, "trials must be >= 1"),
    ({"methods": ("doc", "doc")}, "distinct non-empty method specs"),
    ({"sequence_frames": 0}, "sequence_frames must be an integer >= 1"),
    ({"sequence_frames": -5}, "sequence_frames must be an integer >= 1"),
])
def test_settings_that_make_no_campaign_are_refused(changes, message):
    """No seed, no scene, a repeated seed, no trial, a repeated method or sequences of no frame (the
    CLI refused -5 and 0, the library ran them): a ValueError naming the field."""
    with pytest.raises(ValueError, match=message):
        PresetSettings(**changes)


def test_the_record_is_json_without_the_progress_flag():
    """Tuples become lists, ``progress`` (how it ran, not what) is left out, and it is strict JSON."""
    r = settings_record(PresetSettings(seeds=(0, 1), progress=False))
    assert "progress" not in r and r["seeds"] == [0, 1] and r["scenes"] is None
    assert r["scene"]["size"] == list(StudyScene().size) and isinstance(r["scene"]["pair_frames"], list)
    json.dumps(r, allow_nan=False)
