"""The ``lr`` preset (docvo.study.presets.learning_rate): the rule that chooses the rate on the tuning
cells, the held-out claim that no rate beats the chosen one, and the split of its cells into
tuning and held-out seeds."""

import pytest

from docvo.study.presets.learning_rate.cell import LR_GRID, cells, rates
from docvo.study.presets.learning_rate.report import CHOICE_MARGIN, choice_claims, choose_learning_rate
from docvo.study.settings import PresetSettings


def test_learning_rate_choice_rule():
    """Widest basin among rates within the error margin: a wide but imprecise rate is not chosen."""
    summary = {
        "a": {"success_rate": 0.5, "median_final_rot_deg": 0.10},
        "b": {"success_rate": 0.6, "median_final_rot_deg": 0.14},
        "c": {"success_rate": 0.9, "median_final_rot_deg": 0.40},
    }
    for v in summary.values():
        v["median_final_trans_m"] = 0.01
        v["success_interval"] = {"estimate": v["success_rate"], "low": 0.0, "high": 1.0}
    choice = choose_learning_rate(summary, {"a": 1e-3, "b": 2e-3, "c": 1e-2})
    assert choice["chosen_lr"] == 2e-3


def test_rates_are_the_grid_labelled():
    """Every rate of the grid is one row, labelled ``lr=<rate>``, in the grid's order."""
    assert list(rates().values()) == list(LR_GRID) and list(rates()) == [f"lr={lr:g}" for lr in LR_GRID]


def test_cells_are_the_tuning_cells_then_the_held_out_ones():
    """Tuning cells come first, then the evaluation cells; seed sets that overlap are refused."""
    s = PresetSettings(seeds=(0, 1), tuning_seeds=(100,))
    assert [c.key for c in cells(s, ("street",))] == ["street-seed100", "street-seed0", "street-seed1"]
    with pytest.raises(ValueError):
        cells(PresetSettings(seeds=(0, 1), tuning_seeds=(1,)), ("street",))


def test_the_held_out_claim_is_the_chosen_rate_not_worse_than_each_other_rate():
    """One non-inferiority claim per other rate of the grid, the chosen rate the treatment, at the
    declared 2-point margin, all on success per cell."""
    labels = list(rates())
    claims = choice_claims("lr=0.005", labels)
    assert [c.baseline for c in claims] == [label for label in labels if label != "lr=0.005"]
    assert {(c.treatment, c.kind, c.margin, c.metric, c.better) for c in claims} == {
        ("lr=0.005", "non-inferiority", CHOICE_MARGIN, "success_rate", "higher")}
    assert CHOICE_MARGIN == 0.02
