"""``docvo study --preset optimizers-sequence`` end to end at toy size (rendered scenes: needs GL)."""

import csv
import json

import pytest

from docvo.cli import main
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE, SEQUENCE_OPTIMIZERS, sequence_segment_lengths
from docvo.study.registry import PRESETS

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
@pytest.mark.slow  # 48 sequence runs: about 20 s on two busy cores
def test_optimizers_sequence_rows_csv_and_plot(tmp_path, capsys, gl_context):
    """Every (scene, noise) has the initial-pose row and DOC / DOC+ rows for each optimiser and each
    pyramid depth that fits the image (64 x 24: 1 and 2 levels), each with RTE, RRE and ATE; the CSV
    has one line per row and the plot is written; the CLI prints every row."""
    assert main(["study", "--preset", "optimizers-sequence", "--sequence-frames", "4", "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "optimizers_sequence.json").read_text())
    per_scene = len(SEQUENCE_NOISE) * (1 + 2 * len(SEQUENCE_OPTIMIZERS) * 2)
    assert list(doc["per_scene"]) == list(PRESETS["optimizers-sequence"].default_scenes) and doc["cells"] == ["street-seed0", "room-seed0"]
    for v in doc["per_scene"].values():
        assert len(v["rows"]) == per_scene
        assert all(set(r["metrics"]) == {"rte_percent", "rre_deg_per_100m", "ate_rmse_m"} for r in v["rows"].values())
    done = {(scene, r["method"], r["optimizer"], r["levels"]) for scene, v in doc["per_scene"].items() for r in v["rows"].values()}
    assert ("room", "doc+", "levenberg-marquardt", 2) in done and ("street", "doc", "adam", 1) in done
    with open(tmp_path / "optimizers_sequence.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == len(PRESETS["optimizers-sequence"].default_scenes) * per_scene
    assert (tmp_path / "optimizers_sequence.png").stat().st_size > 0
    out = capsys.readouterr().out
    assert all(label in out for v in doc["per_scene"].values() for label in v["rows"])


def test_sequence_segment_lengths_fit_short_paths():
    """Paths under 13 m (and over 0.13 m) get eight evenly spaced lengths whose longest is <= 60 % of
    the path; longer paths get the default lengths."""
    import numpy as np

    from docvo.metrics.trajectory import default_segment_lengths

    def straight(length, n=41):
        P = np.tile(np.eye(4), (n, 1, 1))
        P[:, 2, 3] = np.linspace(0, length, n)
        return P

    for length in (0.2, 1.4, 5.0, 12.0):
        L = sequence_segment_lengths(straight(length))
        assert len(L) == 8 and L[-1] <= 0.6 * length + 1e-12 and np.allclose(np.diff(L), L[0])
    assert sequence_segment_lengths(straight(0.05))[0] == 0.01  # too short for any step: the smallest
    assert sequence_segment_lengths(straight(150.0)) == default_segment_lengths(straight(150.0))
