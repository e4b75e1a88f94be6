"""docvo train and docvo eval-depth on a sequence directory (the stereo corridor in the KITTI layout)."""

import json

import pytest

from docvo.cli import main
from docvo.networks.checkpoint import load_checkpoint
from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.testing.dataset_layouts import write_kitti_odometry


@pytest.fixture(scope="module")
def directory(tmp_path_factory):
    return write_kitti_odometry(StereoCorridor(n=4, H=32, W=96), tmp_path_factory.mktemp("train") / "seq")


def test_train_then_eval_depth(directory, tmp_path, capsys, one_torch_thread):
    """Two steps of the tiny preset write networks.pt with the overrides and the data paths; eval-depth
    reports the Depth-CNN's AbsRel on the directory."""
    out = tmp_path / "nets"
    argv = ["train", "--data", str(directory), "--val", str(directory), "--out", str(out), "--steps", "2", "--batch-size", "2",
            "--seed", "3", "--threads", "1", "--no-progress"]
    assert main(argv) == 0
    ckpt = load_checkpoint(out / "networks.pt")
    assert ckpt["step"] == 2 and ckpt["train_config"]["seed"] == 3 and ckpt["train_config"]["batch_size"] == 2
    config = json.loads((out / "config.json").read_text())
    assert config["metadata"]["preset"] == "tiny" and config["metadata"]["data"] == [str(directory)]
    said = capsys.readouterr().out   # a finished training says what it wrote and how to use it
    assert "trained to step 2 (training loss" in said and "validation loss " in said and "validation step" not in said
    assert str(out / "networks.pt") in said and str(out / "history.json") in said and "--checkpoint" in said
    assert main(["eval-depth", "--checkpoint", str(out / "networks.pt"), "--data", str(directory)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report[str(directory)]) == {"abs_rel", "abs_rel_median_scaled", "pixels"}


def test_a_second_train_without_resume_is_one_line(directory, tmp_path, capsys, one_torch_thread):
    """The library's "pass resume=True" gets the option that does it."""
    argv = ["train", "--data", str(directory), "--out", str(tmp_path), "--steps", "1", "--batch-size", "2", "--no-progress"]
    assert main(argv) == 0
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo train: error: ") and err[0].endswith("(--resume)")


@pytest.mark.parametrize("damage", ["training_state missing", "optimizer state of another model", "depth weight misshapen"])
def test_resume_from_a_damaged_checkpoint_is_one_line_naming_it(directory, tmp_path, capsys, one_torch_thread, damage):
    """``--resume`` from a checkpoint with the right format tag but a missing or misshapen entry:
    exit 1 and one line naming the checkpoint (before: a KeyError or RuntimeError traceback)."""
    import torch

    argv = ["train", "--data", str(directory), "--out", str(tmp_path), "--steps", "1", "--batch-size", "2", "--no-progress"]
    assert main(argv) == 0
    path = tmp_path / "checkpoint.pt"
    ckpt = torch.load(path, weights_only=True)
    if damage == "training_state missing":
        del ckpt["training_state"]
    elif damage == "optimizer state of another model":
        ckpt["training_state"]["optimizer"]["param_groups"][0]["params"] = [0]
    else:
        key = next(k for k, v in ckpt["depth_state"].items() if v.ndim == 4)
        ckpt["depth_state"][key] = torch.zeros(1)
    torch.save(ckpt, path)
    capsys.readouterr()
    assert main([*argv, "--resume"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo train: error:") and str(path) in err[0], err
    assert "cannot resume training from this checkpoint" in err[0] or "does not fit" in err[0], err
