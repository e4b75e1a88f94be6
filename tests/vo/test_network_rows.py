"""The network half of the demo table (docvo.vo.network_rows): every row from the two experiments
that share the Pose-CNN's initial poses, the Depth-CNN's AbsRel, the JSON beside them, and a
missing checkpoint named before any run (untrained tiny networks, the ``checkpoint`` fixture of
tests/vo/conftest.py: the plumbing, not their accuracy)."""

import json

import pytest

from docvo.correction.config import DOCConfig
from docvo.vo.network_rows import ROWS, run_network_rows
from docvo.vo.settings import ExperimentSettings


def test_network_rows_table_has_every_row(checkpoint, corridor, tmp_path):
    """The network half of the demo table: five rows (Pose-CNN alone; DOC/DOC+ on network and on
    exact depth), the Depth-CNN's AbsRel, and ``network_rows.json`` with the same numbers. The
    Pose-CNN row equals the ``none`` run of the network-depth experiment and the exact-depth rows
    come from runs whose depth source is the ground truth."""
    settings = ExperimentSettings(config=DOCConfig(iterations=2), frames=6, error_map_frames=0, progress=False)
    rows = run_network_rows(corridor, settings, checkpoint, tmp_path, log=lambda s: None)
    assert list(rows.evaluations) == [label for label, _, _ in ROWS]
    assert rows.experiments["gt_depth"].runs["doc"].poses.shape == (6, 4, 4)
    gt_params = json.loads((tmp_path / "gt_depth" / "metrics.json").read_text())
    assert gt_params["parameters"]["depth"] == "gt" and gt_params["parameters"]["init"] == "network"
    assert "Pose-CNN" in json.dumps(gt_params["parameters"]["init_source"])
    saved = json.loads((tmp_path / "network_rows.json").read_text())
    assert saved["rows"]["Pose-CNN alone"]["rte_percent"] == pytest.approx(rows.evaluations["Pose-CNN alone"].rte_percent)
    assert 0 < saved["depth"]["abs_rel"] < float("inf")
    table = rows.table()
    assert all(label in table for label, _, _ in ROWS) and "AbsRel" in table


def test_network_rows_missing_checkpoint_names_it(corridor, tmp_path):
    """A missing checkpoint is a clear error naming the path, before any run starts."""
    with pytest.raises(FileNotFoundError, match="nope.pt"):
        run_network_rows(corridor, ExperimentSettings(progress=False), tmp_path / "nope.pt", tmp_path)
    assert not (tmp_path / "network_depth").exists()
