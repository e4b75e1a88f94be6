"""The pair presets end to end through ``docvo study`` at toy size, one campaign per preset (rendered
scenes: needs GL). Each preset's own cell and report are tested in ``tests/study/presets/test_<preset>.py``."""

import json

import pytest

from docvo.cli import main
from docvo.study.registry import PRESETS

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--seeds", "0-1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
@pytest.mark.parametrize("preset", ["basin", "lr", "masks", "sweeps", "optimizers"])
def test_preset_writes_csv_json_and_plots(preset, tmp_path, capsys):
    """Each pair preset writes trials.csv, summary.json, summary.md and its plots, prints one line
    per configuration with its t interval over cells (lr: one tuning seed and the held-out seeds 0-1),
    and judges its claims as one family (Holm over all of them), printing each verdict."""
    assert main(["study", "--preset", preset, "--out", str(tmp_path), "--tuning-seeds", "100", *TOY]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["preset"] == preset and summary["configurations"]
    scenes = PRESETS[preset].default_scenes
    for name in ("trials.csv", f"perturbations/{scenes[0]}-seed1.csv", "convergence_frequency.png", "error_per_iteration.png", "final_errors.png",
                 "paired_differences.png", "summary.md", "timings.json"):
        assert (tmp_path / name).stat().st_size > 0
    out = capsys.readouterr().out
    assert all(label in out for label in summary["configurations"])
    assert summary["cells"] == [f"{scene}-seed{seed}" for scene in scenes for seed in (0, 1)] and "success, mean over cells (95 % t)" in out
    verdicts = summary["verdicts"]
    expected = {"basin": 3, "lr": 7, "masks": 2 * len(scenes), "sweeps": 2, "optimizers": 2}[preset]
    if preset == "optimizers":  # the equal-time claims join the family where at least 2 cells are usable
        expected += sum(c["usable_cells"] >= 2 for c in json.loads((tmp_path / "equal_time.json").read_text())["comparisons"].values())
    assert len(verdicts) == expected
    assert {v["family_size"] for v in verdicts} == {len(verdicts)} and out.count("verdict: ") == len(verdicts)
    assert summary["verdict_rule"] in (tmp_path / "summary.md").read_text()
    if preset == "lr":
        assert (tmp_path / "learning_rate.png").is_file() and "chosen learning rate on the tuning seeds [100]" in out
        assert summary["learning_rate"]["tuning_seeds"] == [100] and (tmp_path / "tuning" / "summary.json").is_file()
        assert summary["reference"] == summary["learning_rate"]["chosen_label"]
    if preset == "basin":
        assert len(summary["energy_minimum"]) == 2 * 2  # two pairs in each of the two cells
    if preset == "sweeps":
        assert set(summary["configurations"]) == set(summary["sweep_rows"])
    if preset == "optimizers":
        assert {c["config"]["optimizer"] for c in summary["configurations"].values()} == {"adam", "gauss-newton", "levenberg-marquardt"}
        assert (tmp_path / "error_vs_time.png").stat().st_size > 0
        eq = json.loads((tmp_path / "equal_time.json").read_text())
        # The two Adam rows interpolated between bracket the row's median time by their median times;
        # a row is judged, in the preset's family, exactly when at least 2 of its cells are usable.
        median = {label: r["median_cell_seconds"] for label, r in eq["rows"].items()}
        for row, c in eq["comparisons"].items():
            for cell in c["cells"]:
                if cell["bracket"] is not None:
                    low, high = (median[a] for a in cell["bracket"])
                    assert low <= median[row] <= high, (row, cell)
            assert (c["verdict"] is not None) == (c["usable_cells"] >= 2) and (c["verdict"] is None or c["verdict"] in verdicts)
        assert "optimizers at equal wall time" in (tmp_path / "equal_time.md").read_text()
    if preset == "masks":
        assert "occlusion (compensated, d_m = 2 m)" in summary["configurations"]
