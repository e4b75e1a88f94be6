"""The ``sweeps`` preset (docvo.study.presets.sweeps): each sweep row is a valid change of the cell's
scene, depth and config, and its claims compare its rows. The preset's campaign end to end is in
``tests/study/test_presets_cli.py``; margins and the one family in
``tests/study/presets/test_preset_claims.py``."""

from dataclasses import replace

from docvo.correction.config import DOCConfig
from docvo.study.presets.sweeps.cell import SWEEP_ROWS
from docvo.study.presets.sweeps.report import CLAIMS
from docvo.study.settings import StudyScene


def test_every_row_is_a_valid_change_of_scene_and_config():
    """Each row's scene changes are StudyScene fields and its config changes DOCConfig fields; the
    first row is the default (no change, exact depth)."""
    for label, (scene_changes, noise, config_changes) in SWEEP_ROWS.items():
        replace(StudyScene(), **scene_changes)
        replace(DOCConfig(), **config_changes)
        assert noise is None or (len(noise) == 2 and min(noise) >= 0), label
    assert next(iter(SWEEP_ROWS.values())) == ({}, None, {})


def test_claims_compare_sweep_rows():
    """Every claim's treatment and baseline are sweep rows: truncation against plain L1 as
    superiority at 2 points, SSIM against truncated L1 as non-inferiority at 5 ("about as good":
    SSIM better is not "reversed")."""
    assert all({c.treatment, c.baseline} <= set(SWEEP_ROWS) for c in CLAIMS)
    assert [(c.treatment, c.baseline, c.kind, c.margin) for c in CLAIMS] == [
        ("truncated L1 (default)", "loss: L1", "superiority", 0.02), ("loss: SSIM + L1", "truncated L1 (default)", "non-inferiority", 0.05)]
