"""The ``ablation`` preset (docvo.study.presets.ablation): per scene, Table III's rows with RTE, RRE and
ATE, and the paper's four claims judged on each metric, through ``docvo study`` at toy size (rendered
scenes: needs GL)."""

import json

import pytest

from docvo.cli import main

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
def test_ablation_preset_rows(tmp_path):
    """The ablation writes, per scene, Table III's eight rows, the d_m sweep and the initial poses,
    each with RTE, RRE and ATE per cell and their means, and judges the paper's four claims on each
    metric with margins of 5 % of row (f) (one cell per scene: every verdict inconclusive)."""
    assert main(["study", "--preset", "ablation", "--sequence-frames", "5", "--scene", "street", "street-occluders",
                 "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "ablation.json").read_text())
    assert list(doc["per_scene"]) == ["street", "street-occluders"]
    for r in doc["per_scene"].values():
        assert len(r["rows"]) == 12 and {"(f) d_m = 2 m", "(f) no d_m"} <= set(r["rows"])
        assert all(set(row["metrics"]) == {"rte_percent", "rre_deg_per_100m", "ate_rmse_m"} for row in r["rows"].values())
        assert len(r["verdicts"]) == 12 and {v["verdict"] for v in r["verdicts"]} == {"inconclusive"}
        f = r["rows"]["(f) DOC"]["metrics"]["rte_percent"]["estimate"]
        assert next(v for v in r["verdicts"] if v["metric"] == "rte_percent")["margin"] == pytest.approx(0.05 * f, rel=0.05)  # 2 significant digits
    text = (tmp_path / "ablation.md").read_text()
    assert "## street-occluders" in text and "Verdicts (RTE / RRE / ATE) per scene" in text
    assert (tmp_path / "ablation_differences.png").is_file()
