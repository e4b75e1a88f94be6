"""``docvo eval-depth`` (docvo.cli.eval_depth): the Depth-CNN of a networks checkpoint evaluated on
each sequence directory, printed as one JSON object keyed by directory; both options are required.
(A checkpoint that ``docvo train`` wrote is evaluated in ``test_train.py``.)"""

import json

import pytest

from docvo.cli import main
from docvo.networks.checkpoint import save_checkpoint
from docvo.networks.config import DepthNetConfig, PoseNetConfig
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.testing.dataset_layouts import write_kitti_odometry


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """Untrained tiny networks: the test checks the command, not their accuracy."""
    path = tmp_path_factory.mktemp("nets") / "networks.pt"
    save_checkpoint(path, DepthNet(DepthNetConfig(width=0.25, num_stages=2, num_scales=2, height=32, width_px=96)),
                    PoseNet(PoseNetConfig(width=0.25, num_stages=2, height=32, width_px=96)))
    return path


def test_one_report_per_directory(checkpoint, tmp_path, capsys, one_torch_thread):
    """Two directories: a JSON object with both, each with the metric and median-scaled AbsRel and
    the pixel count over its frames with ground-truth depth."""
    dirs = [write_kitti_odometry(StereoCorridor(n=2, H=32, W=96, seed=s), tmp_path / f"seq{s}") for s in (0, 1)]
    assert main(["eval-depth", "--checkpoint", str(checkpoint), "--data", *map(str, dirs)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert list(report) == [str(d) for d in dirs]
    for r in report.values():
        assert set(r) == {"abs_rel", "abs_rel_median_scaled", "pixels"} and r["pixels"] > 0 and r["abs_rel"] >= 0


def test_checkpoint_and_data_are_required(capsys):
    """Without either option the parser refuses with exit status 2, naming the option."""
    for argv, missing in ((["eval-depth", "--data", "d"], "--checkpoint"), (["eval-depth", "--checkpoint", "c"], "--data")):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2 and missing in capsys.readouterr().err
