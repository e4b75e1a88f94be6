"""``docvo run --depth network --init network --checkpoint PATH``: the networks feed the pipeline
(the untrained ``checkpoint`` fixture: tests/vo/conftest.py). The demo table's network rows:
tests/vo/test_network_rows.py."""

import json

from docvo.cli import main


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
