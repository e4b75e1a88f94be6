"""Checkpoints: configuration recorded, models rebuilt from the file alone, atomic writes."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from docvo.networks.checkpoint import load_checkpoint, load_networks, save_checkpoint
from docvo.networks.config import DepthNetConfig, PoseNetConfig
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet


def make_nets() -> tuple[DepthNet, PoseNet]:
    torch.manual_seed(3)
    d = DepthNet(DepthNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, num_scales=3, min_depth=1.0, max_depth=50.0,
                                height=32, width_px=96))
    p = PoseNet(PoseNetConfig(width=0.25, num_stages=3, blocks_per_stage=1, height=32, width_px=96))
    # One train-mode pass so that batch-norm running statistics differ from their initial values.
    d(torch.rand(2, 3, 32, 96))
    p(torch.rand(2, 3, 32, 96), torch.rand(2, 3, 32, 96))
    return d.eval(), p.eval()


def test_round_trip_same_outputs(tmp_path: Path) -> None:
    d, p = make_nets()
    path = save_checkpoint(tmp_path / "nets.pt", d, p, step=7, metadata={"note": "x"})
    d2, p2 = load_networks(path)
    assert not d2.training and not p2.training
    assert d2.config == d.config and p2.config == p.config
    x, y = torch.rand(1, 3, 32, 96), torch.rand(1, 3, 32, 96)
    for a, b in zip(d(x).depth + d(x).explainability, d2(x).depth + d2(x).explainability):
        assert torch.equal(a, b)
    assert torch.equal(p(x, y), p2(x, y))
    ckpt = load_checkpoint(path)
    assert ckpt["step"] == 7 and ckpt["metadata"] == {"note": "x"} and ckpt["depth_config"]["max_depth"] == 50.0


def test_save_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    d, p = make_nets()
    path = save_checkpoint(tmp_path / "nets.pt", d, p, step=1)
    before = path.read_bytes()

    def fail(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", fail)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, d, p, step=2)
    assert path.read_bytes() == before
    assert sorted(f.name for f in tmp_path.iterdir()) == ["nets.pt"]  # no temporary left behind


def test_rejects_foreign_file(tmp_path: Path) -> None:
    torch.save({"state_dict": {}}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="not a docvo network checkpoint"):
        load_networks(tmp_path / "other.pt")


def _edited(tmp_path: Path, edit) -> Path:
    """A valid checkpoint (right format tag) with ``edit(ckpt)`` applied to its dict."""
    d, p = make_nets()
    path = save_checkpoint(tmp_path / "nets.pt", d, p, step=1)
    ckpt = torch.load(path, weights_only=True)
    edit(ckpt)
    torch.save(ckpt, path)
    return path


def _first_weight(state: dict) -> str:
    return next(k for k, v in state.items() if v.ndim == 4)


@pytest.mark.parametrize("case,edit,message", [
    ("missing entry", lambda c: c.pop("depth_state"), r"nets.pt: checkpoint entry 'depth_state' is missing"),
    ("entry not a dict", lambda c: c.__setitem__("pose_config", [1, 2]), r"entry 'pose_config' is a list, not a dict"),
    ("unknown config field", lambda c: c["depth_config"].__setitem__("wings", 2), r"entry 'depth_config' does not describe a network"),
    ("misshapen weight", lambda c: c["pose_state"].__setitem__(_first_weight(c["pose_state"]), torch.zeros(1, 1, 1, 1)),
     r"entry 'pose_state' does not fit the network its 'pose_config' describes: .*size mismatch"),
    ("missing weight", lambda c: c["depth_state"].pop(_first_weight(c["depth_state"])), r"entry 'depth_state' does not fit.*Missing key"),
])
def test_a_checkpoint_with_a_missing_or_misshapen_entry_is_a_data_format_error(tmp_path, case, edit, message):
    """The format tag is right but an entry is not: a DataFormatError naming the file and the entry
    (before: KeyError or torch's RuntimeError, a traceback from the command line)."""
    from docvo.errors import DataFormatError

    path = _edited(tmp_path, edit)
    with pytest.raises(DataFormatError, match=message):
        load_networks(path)
