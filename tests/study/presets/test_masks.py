"""The ``masks`` preset (docvo.study.presets.masks): the street of its cells gets moving cars, its rows
start from no mask, and its claims compare two of its rows on each scene variant. The preset's
campaign end to end is in ``tests/study/test_presets_cli.py``; margins and the one family in
``tests/study/presets/test_preset_claims.py``."""

import pytest

from docvo.study.presets.masks.cell import configurations, scene_for
from docvo.study.presets.masks.report import CLAIMS, scene_tests
from docvo.study.settings import StudyScene


def test_the_plain_street_gets_four_moving_cars_and_other_scenes_keep_theirs():
    """Only the street without parameters is changed (4 moving cars); a street with parameters and
    any other scene are returned as given."""
    assert scene_for(StudyScene(scene="street")).scene_params == {"n_moving_cars": 4}
    own = StudyScene(scene="street", scene_params={"n_moving_cars": 1})
    assert scene_for(own) == own
    assert scene_for(StudyScene(scene="street-occluders")) == StudyScene(scene="street-occluders")


def test_rows_start_from_no_mask_and_the_claims_compare_two_rows():
    """The reference row uses neither mask; "both" uses both; "masks help" is both vs no mask and
    the d_m claim both without d_m vs both (d_m = 5 m), superiority at 2 points."""
    rows = configurations()
    label, (_, first) = next(iter(rows.items()))
    assert label == "no mask" and not first.occlusion_mask and not first.explainability_mask
    assert rows["both"][1].occlusion_mask and rows["both"][1].explainability_mask
    assert rows["both"][1].d_max == 5.0 and rows["both (no d_m)"][1].d_max == float("inf")
    assert [(c.treatment, c.baseline, c.kind, c.margin) for c in CLAIMS] == [
        ("both", "no mask", "superiority", 0.02), ("both (no d_m)", "both", "superiority", 0.02)]


def _summary(per_scene: dict[str, int]) -> dict:
    cells = [(scene, s) for scene, n in per_scene.items() for s in range(n)]
    rates = {"no mask": 0.1, "both": 0.3, "both (no d_m)": 0.5}
    return {label: {"cells": {f"{scene}-seed{s}": {"scene": scene, "success_rate": r + 0.01 * s} for scene, s in cells}}
            for label, r in rates.items()}


def test_claims_are_tested_on_each_scenes_cells():
    """One test per claim and scene (``where`` = the scene, scenes in the cells' order), on that
    scene's cells only; a claim whose row is missing is a ValueError naming it."""
    tests = scene_tests(_summary({"street": 3, "street-occluders": 2}), CLAIMS)
    assert [(t.claim.name, t.where, len(t.treatment_values)) for t in tests] == [
        ("masks help", "street", 3), ("dropping d_m helps", "street", 3),
        ("masks help", "street-occluders", 2), ("dropping d_m helps", "street-occluders", 2)]
    assert list(tests[0].treatment_values) == pytest.approx([0.3, 0.31, 0.32])
    summary = _summary({"street": 2})
    del summary["both (no d_m)"]
    with pytest.raises(ValueError, match="'both \\(no d_m\\)'"):
        scene_tests(summary, CLAIMS)
