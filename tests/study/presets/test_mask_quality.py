"""The ``mask-quality`` preset (docvo.study.presets.mask_quality): precision and recall of every mask
per scene variant, with the phenomenon shares, through ``docvo study`` at toy size (rendered scenes:
needs GL)."""

import json

import pytest

from docvo.cli import main

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
def test_mask_quality_preset(tmp_path):
    """``mask-quality`` writes precision and recall of every mask, per variant, with the phenomenon
    shares (means over cells with t intervals); the shipped network's explainability is measured when
    its checkpoint is present."""
    assert main(["study", "--preset", "mask-quality", "--scene", "street", "street-traffic", "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "mask_quality.json").read_text())
    assert list(doc["variants"]) == ["street", "street-traffic"]
    masks = doc["variants"]["street-traffic"]["masks"]
    assert {"occlusion_printed_dm5", "occlusion_compensated_no_dm", "truncation_vs_unexplainable"} <= set(masks)
    assert doc["variants"]["street-traffic"]["shares"]["dynamic"]["estimate"] > doc["variants"]["street"]["shares"]["dynamic"]["estimate"]
    assert ("explainability_shipped" in masks) == (doc["checkpoint"] is not None)
    text = (tmp_path / "mask_quality.md").read_text()
    assert "**street-traffic**" in text and "occluded within 5 m" in text
    assert "95 % t interval" in text and "BCa" not in text and "bootstrap" not in text  # intervals over cells are t intervals
    assert (tmp_path / "mask_quality.png").stat().st_size > 0
