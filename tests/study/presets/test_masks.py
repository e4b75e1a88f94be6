"""The ``masks`` preset (docvo.study.presets.masks): the street of its cells gets moving cars, its rows
start from no mask, and its claim compares two of its rows. The preset's campaign end to end is in
``tests/study/test_presets_cli.py``."""

from docvo.study.presets.masks.cell import configurations, scene_for
from docvo.study.presets.masks.report import CLAIMS
from docvo.study.settings import StudyScene


def test_the_plain_street_gets_four_moving_cars_and_other_scenes_keep_theirs():
    """Only the street without parameters is changed (4 moving cars); a street with parameters and
    any other scene are returned as given."""
    assert scene_for(StudyScene(scene="street")).scene_params == {"n_moving_cars": 4}
    own = StudyScene(scene="street", scene_params={"n_moving_cars": 1})
    assert scene_for(own) == own
    assert scene_for(StudyScene(scene="street-occluders")) == StudyScene(scene="street-occluders")


def test_rows_start_from_no_mask_and_the_claim_compares_two_rows():
    """The reference row uses neither mask; "both" uses both; the claim's treatment and baseline are rows."""
    rows = configurations()
    label, (_, first) = next(iter(rows.items()))
    assert label == "no mask" and not first.occlusion_mask and not first.explainability_mask
    assert rows["both"][1].occlusion_mask and rows["both"][1].explainability_mask
    assert all({c.treatment, c.baseline} <= set(rows) for c in CLAIMS)
