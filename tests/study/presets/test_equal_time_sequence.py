"""The equal-time sequence preset: DOC's four optimiser rows per noise model on the street and room
sequences, each with its wall time per frame; each second-order row is set against Adam at its own
time per cell (usable or not) with both neighbouring Adam rows, and the outputs are written."""

import csv
import json

import pytest

from docvo.cli import main
from docvo.study.presets.equal_time_sequence.cell import ROWS, row_label
from docvo.study.presets.equal_time_sequence.report import ADAM_ROWS, SECOND_ORDER_ROWS
from docvo.study.presets.optimizers_sequence.cell import SEQUENCE_NOISE
from docvo.study.registry import PRESETS

TOY = ["--size", "64x24", "--frames", "4", "--pairs", "2", "3", "--trials", "1", "--no-progress", "--workers", "0"]


@pytest.mark.gl
def test_equal_time_sequence_rows_pairs_and_outputs(tmp_path, capsys, gl_context):
    """Every (scene, noise) has the initial poses and the four rows with RTE, ATE and a positive wall
    time per frame; each second-order row's cells are usable or not (none lost), its neighbouring
    Adam rows are Adam rows no slower (faster) and no faster (slower) than it; the CSV has one line
    per run and the figure and table are written."""
    assert main(["study", "--preset", "equal-time-sequence", "--sequence-frames", "4", "--out", str(tmp_path), *TOY]) == 0
    doc = json.loads((tmp_path / "equal_time_sequence.json").read_text())
    assert list(doc["per_scene"]) == list(PRESETS["equal-time-sequence"].default_scenes)
    for v in doc["per_scene"].values():
        assert len(v["rows"]) == len(SEQUENCE_NOISE) * (1 + len(ROWS))
        for noise in SEQUENCE_NOISE:
            t = {row: v["rows"][row_label(noise, row)]["seconds_per_frame"]["estimate"] for row in ROWS}
            assert all(x > 0 for x in t.values())
            for row in SECOND_ORDER_ROWS:
                e = v["equal_time"][noise][row]
                assert sorted(e["cells_used"] + e["unusable_cells"]) == sorted(v["cells"])
                faster, slower = e["neighbours"]["faster"], e["neighbours"]["slower"]
                assert faster is None or (faster["adam_row"] in ADAM_ROWS and t[faster["adam_row"]] <= t[row])
                assert slower is None or (slower["adam_row"] in ADAM_ROWS and t[slower["adam_row"]] >= t[row])
    assert doc["verdicts"] == []  # one cell per scene: fewer than 2 usable cells, no verdict
    with open(tmp_path / "equal_time_sequence.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == len(PRESETS["equal-time-sequence"].default_scenes) * len(SEQUENCE_NOISE) * (1 + len(ROWS))
    assert (tmp_path / "equal_time_sequence.png").stat().st_size > 0
    assert "wall time per frame" in (tmp_path / "equal_time_sequence.md").read_text()
    out = capsys.readouterr().out
    assert all(row_label(noise, row) in out for noise in SEQUENCE_NOISE for row in ROWS)
