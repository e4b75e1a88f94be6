"""``docvo run --depth network --init network --checkpoint PATH``: the networks feed the pipeline."""

import json

import pytest

from docvo.cli import main
from docvo.networks.checkpoint import save_checkpoint
from docvo.networks.config import DepthNetConfig, PoseNetConfig
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """Untrained tiny networks: the test checks the plumbing, not their accuracy."""
    path = tmp_path_factory.mktemp("nets") / "networks.pt"
    depth = DepthNet(DepthNetConfig(width=0.25, num_stages=2, num_scales=2, height=32, width_px=96))
    pose = PoseNet(PoseNetConfig(width=0.25, num_stages=2, height=32, width_px=96))
    save_checkpoint(path, depth, pose)
    return path


def test_run_with_network_depth_and_poses(checkpoint, tmp_path, capsys):
    """Network depth and initial poses run through none / DOC / DOC+ and are recorded as the sources."""
    argv = ["run", "analytic", "--frames", "5", "--working-size", "96x32", "--depth", "network", "--init", "network",
            "--checkpoint", str(checkpoint), "--out", str(tmp_path), "--no-progress", "--iterations", "3"]
    assert main(argv) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    text = json.dumps(metrics)
    assert "Depth-CNN" in text and "Pose-CNN" in text


def test_network_without_checkpoint_is_one_line_error(tmp_path, capsys):
    """Asking for network sources without --checkpoint is a clear one-line error."""
    assert main(["run", "analytic", "--frames", "3", "--depth", "network", "--out", str(tmp_path), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--checkpoint" in err[0]


def test_network_rows_table_has_every_row(checkpoint, corridor, tmp_path):
    """The network half of the demo table: five rows (Pose-CNN alone; DOC/DOC+ on network and on
    exact depth), the Depth-CNN's AbsRel, and ``network_rows.json`` with the same numbers. The
    Pose-CNN row equals the ``none`` run of the network-depth experiment and the exact-depth rows
    come from runs whose depth source is the ground truth."""
    from docvo.correction.config import DOCConfig
    from docvo.vo.settings import ExperimentSettings
    from docvo.vo.network_rows import ROWS, run_network_rows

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
    from docvo.vo.settings import ExperimentSettings
    from docvo.vo.network_rows import run_network_rows

    with pytest.raises(FileNotFoundError, match="nope.pt"):
        run_network_rows(corridor, ExperimentSettings(progress=False), tmp_path / "nope.pt", tmp_path)
    assert not (tmp_path / "network_depth").exists()
