"""Study presets end to end through ``docvo study`` at toy size (rendered scenes: needs GL)."""

import json

import pytest

from docvo.cli import main
from docvo.study.presets.learning_rate.report import choose_learning_rate
from docvo.study.registry import PRESETS, run_preset

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
@pytest.mark.parametrize("preset", ["basin", "lr", "masks", "sweeps", "optimizers"])
def test_preset_writes_csv_json_and_plots(preset, tmp_path, capsys):
    """Each pair preset writes trials.csv, summary.json, summary.md and its plots, and prints one line
    per configuration with its Wilson interval (lr: one tuning seed and the held-out seed 0)."""
    assert main(["study", "--preset", preset, "--out", str(tmp_path), "--tuning-seeds", "100", *TOY]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["preset"] == preset and summary["configurations"]
    for name in ("trials.csv", "perturbations/seed0.csv", "convergence_frequency.png", "error_per_iteration.png", "final_errors.png",
                 "paired_differences.png", "summary.md", "timings.json"):
        assert (tmp_path / name).stat().st_size > 0
    out = capsys.readouterr().out
    assert all(label in out for label in summary["configurations"])
    scenes = PRESETS[preset].default_scenes
    assert summary["cells"] == [f"{scene}-seed0" for scene in scenes] and "Wilson" in out
    if preset == "lr":
        assert (tmp_path / "learning_rate.png").is_file() and "chosen learning rate on the tuning seeds [100]" in out
        assert summary["learning_rate"]["tuning_seeds"] == [100] and (tmp_path / "tuning" / "summary.json").is_file()
        assert summary["reference"] == summary["learning_rate"]["chosen_label"]
    if preset == "basin":
        assert len(summary["energy_minimum"]) == 2
    if preset == "sweeps":
        assert set(summary["configurations"]) == set(summary["sweep_rows"])
    if preset == "optimizers":
        assert {c["config"]["optimizer"] for c in summary["configurations"].values()} == {"adam", "gauss-newton", "levenberg-marquardt"}
        assert (tmp_path / "error_vs_time.png").stat().st_size > 0
        eq = json.loads((tmp_path / "equal_time.json").read_text())
        # Every second-order pyramid row is paired with an Adam row that took at least as long (or none).
        seconds = json.loads((tmp_path / "timings.json").read_text())["configurations"]
        for row, adam in eq["pairs"].items():
            assert adam is None or seconds[adam]["seconds"] >= seconds[row]["seconds"]
        assert len(eq["verdicts"]) == sum(a is not None for a in eq["pairs"].values())
        assert "optimizers at equal wall time" in (tmp_path / "equal_time.md").read_text()
    if preset == "masks":
        assert "occlusion (compensated, d_m = 2 m)" in summary["configurations"]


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


@pytest.mark.gl
def test_mask_quality_preset(tmp_path):
    """``mask-quality`` writes precision and recall of every mask, per variant, with the phenomenon
    shares; the shipped network's explainability is measured when its checkpoint is present."""
    assert main(["study", "--preset", "mask-quality", "--scene", "street", "street-traffic", "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "mask_quality.json").read_text())
    assert list(doc["variants"]) == ["street", "street-traffic"]
    masks = doc["variants"]["street-traffic"]["masks"]
    assert {"occlusion_printed_dm5", "occlusion_compensated_no_dm", "truncation_vs_unexplainable"} <= set(masks)
    assert doc["variants"]["street-traffic"]["shares"]["dynamic"]["estimate"] > doc["variants"]["street"]["shares"]["dynamic"]["estimate"]
    assert ("explainability_shipped" in masks) == (doc["checkpoint"] is not None)
    text = (tmp_path / "mask_quality.md").read_text()
    assert "**street-traffic**" in text and "occluded within 5 m" in text
    assert (tmp_path / "mask_quality.png").stat().st_size > 0


def test_unknown_preset_and_bad_pairs(tmp_path, capsys):
    """Unknown preset names are refused by the parser; pairs outside the sequence give one error line."""
    with pytest.raises(SystemExit) as e:
        main(["study", "--preset", "nope", "--out", str(tmp_path)])
    assert e.value.code == 2
    assert main(["study", "--preset", "basin", "--frames", "4", "--pairs", "7", "--out", str(tmp_path)]) == 1
    assert "--pairs" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown study preset"):
        run_preset("nope", tmp_path)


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
