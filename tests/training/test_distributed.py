"""Two CPU processes under DistributedDataParallel (gloo), launched as torchrun would launch them."""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp

from docvo.synthetic.stereo_corridor import StereoCorridor
from docvo.training.config import TrainConfig
from docvo.training.distributed import init_distributed
from docvo.training.model import TrainingModel
from docvo.training.trainer import CHECKPOINT, train


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def worker(rank: int, world: int, port: int, out: str, config: TrainConfig) -> None:
    """One rank: the environment torchrun sets, then the ordinary training entry point."""
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank), WORLD_SIZE=str(world), LOCAL_RANK=str(rank))
    torch.set_num_threads(1)
    result = train(config, [StereoCorridor(n=6, seed=0)], Path(out) / "run", progress=False)
    params = {f"depth.{k}": v for k, v in result.depth_net.named_parameters()}
    params.update({f"pose.{k}": v for k, v in result.pose_net.named_parameters()})
    torch.save({k: v.detach().clone() for k, v in params.items()}, Path(out) / f"rank{rank}.pt")


def test_two_gloo_processes_end_with_identical_parameters(make_config, tmp_path: Path) -> None:
    """Each rank trains on its half of every global batch; gradient averaging keeps the parameters
    identical (bit for bit) on both ranks, training moved them, and only rank 0 wrote a checkpoint."""
    config = make_config(steps=4)
    mp.spawn(worker, args=(2, free_port(), str(tmp_path), config), nprocs=2, join=True)
    p0, p1 = torch.load(tmp_path / "rank0.pt"), torch.load(tmp_path / "rank1.pt")
    assert p0.keys() == p1.keys() and len(p0) > 0
    for k in p0:
        assert torch.equal(p0[k], p1[k]), k
    torch.manual_seed(0)  # the training seed: the initial weights
    init = TrainingModel(config)
    moved = [not torch.equal(p0[f"depth.{k}"], v) for k, v in init.depth_net.named_parameters()]
    assert sum(moved) > len(moved) // 2
    assert (tmp_path / "run" / CHECKPOINT).exists()
    assert not [f for f in (tmp_path / "run").iterdir() if f.name.startswith(".")]  # no stray temporaries


def test_unknown_or_missing_device_is_a_value_error() -> None:
    """An unknown device name, or 'cuda' where torch sees no GPU, is refused with a ValueError naming it
    (a user error for the command line, not a traceback from deep in torch)."""
    with pytest.raises(ValueError, match="device must be one of"):
        init_distributed("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="device='cuda'"):
            init_distributed("cuda")
    assert init_distributed("auto").device.type == ("cuda" if torch.cuda.is_available() else "cpu")
