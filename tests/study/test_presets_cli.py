"""Study presets end to end through ``docvo study`` at toy size (rendered scenes: needs GL)."""

import json

import pytest

from docvo.cli import main
from docvo.study.presets.learning_rate import choose_learning_rate
from docvo.study.registry import run_preset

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
    assert summary["cells"] == ["street-seed0"] and "Wilson" in out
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
    if preset == "masks":
        q = summary["mask_quality"][0]
        assert {"occlusion_printed_paper_dm", "occlusion_compensated_no_dm", "truncation_vs_unexplainable"} <= set(q)


@pytest.mark.gl
def test_ablation_preset_rows(tmp_path):
    """The ablation writes Table III's eight rows plus the initial poses, each with RTE, RRE and ATE
    per cell and their means, and judges the paper's four claims on each metric (one cell: every
    verdict inconclusive)."""
    assert main(["study", "--preset", "ablation", "--sequence-frames", "5", "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "ablation.json").read_text())
    assert len(doc["rows"]) == 9
    assert all(set(r["metrics"]) == {"rte_percent", "rre_deg_per_100m", "ate_rmse_m"} for r in doc["rows"].values())
    assert len(doc["verdicts"]) == 12 and {v["verdict"] for v in doc["verdicts"]} == {"inconclusive"}
    assert (tmp_path / "ablation.md").is_file() and (tmp_path / "ablation_differences.png").is_file()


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
