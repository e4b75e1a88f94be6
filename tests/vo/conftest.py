"""Shared fixtures of the pipeline tests: a tiny analytic corridor (no GL needed) and a checkpoint
of untrained tiny networks."""

import pytest

from docvo.networks.checkpoint import save_checkpoint
from docvo.networks.config import DepthNetConfig, PoseNetConfig
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet
from docvo.synthetic.corridor import AnalyticSequence, warmed_corridor


@pytest.fixture(scope="session")
def corridor() -> AnalyticSequence:
    """12 frames at 96x32 of the ray-cast street corridor, rendered once per session."""
    return warmed_corridor(12, (96, 32))


@pytest.fixture(autouse=True)
def _one_thread(one_torch_thread):
    """Every test here runs with one torch thread (tests/conftest.py)."""


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """Untrained tiny networks: the test checks the plumbing, not their accuracy."""
    path = tmp_path_factory.mktemp("nets") / "networks.pt"
    depth = DepthNet(DepthNetConfig(width=0.25, num_stages=2, num_scales=2, height=32, width_px=96))
    pose = PoseNet(PoseNetConfig(width=0.25, num_stages=2, height=32, width_px=96))
    save_checkpoint(path, depth, pose)
    return path
