"""The pair presets end to end through ``docvo study`` at toy size, one campaign per preset (rendered
scenes: needs GL). Each preset's own cell and report are tested in ``tests/study/presets/test_<preset>.py``."""

import json

import pytest

from docvo.cli import main
from docvo.study.registry import PRESETS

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
