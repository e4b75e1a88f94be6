"""Training loop of the Depth-CNN and Pose-CNN: :func:`train` (what ``docvo train`` calls).

Run under ``torchrun`` for data parallelism (:mod:`docvo.training.distributed`).

* **Seeded**: the seed fixes the initial weights and the data order.  The order is a function of
  the step alone (sample ``k = step * batch + j`` is element ``k mod n`` of the permutation of
  epoch ``k // n``, drawn from ``seed``), so a resumed run reads the same batches as an
  uninterrupted one.  There is no data augmentation (left/right flips would swap the stereo rig).
* **Schedule**: Adam at ``lr``, dropped 10x for the last quarter of the steps (the paper's 15 + 5
  epochs at 1e-4 / 1e-5).
* **Outputs** in ``out_dir``: ``config.json`` (configuration, seed, data paths), ``checkpoint.pt``
  (latest, with optimiser, scheduler and RNG state; written atomically every ``checkpoint_every``
  steps and at the end), ``networks.pt`` (final weights and configs only, for ``docvo run``) and
  ``history.json`` (training losses every ``log_every`` steps, validation results every
  ``val_every`` steps).
* **Resume**: ``resume=True`` restores everything from ``checkpoint.pt`` and continues from its step;
  the configuration must be the one the checkpoint was trained with.
* **Distributed**: each of the ``WORLD_SIZE`` processes takes samples ``j`` with
  ``j % WORLD_SIZE == RANK`` of every global batch (``batch_size`` must be divisible by it); only
  rank 0 validates, logs and writes.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence as SequenceType

import torch
from torch.utils.data import default_collate
from tqdm import tqdm

from docvo.data.atomic import prepare_output_dir, write_json_atomic
from docvo.data.run_directory import OutputFolderError
from docvo.errors import DataFormatError
from docvo.memory import BYTES_PER_PIXEL_TRAINING, check_memory
from docvo.networks.checkpoint import load_checkpoint, save_checkpoint
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet
from docvo.threads import limit_threads
from docvo.training.config import TrainConfig
from docvo.training.dataset import FrameTriplets, SequenceLike
from docvo.training.distributed import DistInfo, barrier, init_distributed, mean_over_ranks, shutdown_distributed, wrap_model
from docvo.training.evaluation import evaluate
from docvo.training.model import TrainingModel

CHECKPOINT = "checkpoint.pt"
NETWORKS = "networks.pt"
HISTORY = "history.json"
CONFIG = "config.json"


@dataclass
class TrainResult:
    """What a training run leaves: the step reached, its logs and the trained networks."""

    step: int
    history: list[dict[str, float]]
    val_history: list[dict[str, float]]
    depth_net: DepthNet
    pose_net: PoseNet
    out_dir: Path
    metadata: dict[str, Any] = field(default_factory=dict)
    is_main: bool = True   # this process is rank 0 (the one that wrote the files)


def batch_indices(step: int, batch_size: int, n: int, seed: int) -> list[int]:
    """Dataset indices of the global batch at ``step`` (a per-epoch seeded permutation of ``0..n-1``)."""
    out: list[int] = []
    perms: dict[int, list[int]] = {}
    for k in range(step * batch_size, (step + 1) * batch_size):
        epoch, j = divmod(k, n)
        if epoch not in perms:
            g = torch.Generator().manual_seed(seed * 1_000_003 + epoch)
            perms[epoch] = torch.randperm(n, generator=g).tolist()
        out.append(perms[epoch][j])
    return out


def config_differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """Names of top-level fields whose values differ between two config dicts."""
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def train(
    config: TrainConfig,
    train_sequences: SequenceType[SequenceLike],
    out_dir: str | os.PathLike,
    *,
    val_sequences: SequenceType[SequenceLike] | None = None,
    resume: bool = False,
    progress: bool = True,
    stop_at: int | None = None,
    device: str = "cpu",
    metadata: dict[str, Any] | None = None,
) -> TrainResult:
    """Train the Depth-CNN and Pose-CNN on ``train_sequences``; see the module docstring.

    Args:
        config: the run's configuration (``steps``, ``seed``, loss weights, network sizes).
        train_sequences: sequences with the :class:`~docvo.training.dataset.SequenceLike` interface (at least 3 frames each).
        out_dir: output directory; without ``resume`` it must be new or empty (a user's files are never overwritten).
        val_sequences: held-out sequences for validation (none: no validation).
        resume: continue from ``out_dir/checkpoint.pt``.
        progress: show a tqdm bar (rank 0 only) with the loss and images per second.
        stop_at: stop after this step as if interrupted (the schedule still assumes ``config.steps``).
        device: ``"cpu"``, ``"cuda"`` or ``"auto"``.
        metadata: extra facts written into ``config.json`` and the checkpoints (data paths, ...).
    """
    check_memory(f"batch_size={config.batch_size} at {config.width}x{config.height}",
                  config.batch_size * config.width * config.height * BYTES_PER_PIXEL_TRAINING)
    info = init_distributed(device)
    try:
        return _train(config, train_sequences, Path(out_dir), val_sequences, resume, progress, stop_at, info, metadata or {})
    finally:
        shutdown_distributed(info)


def _train(
    config: TrainConfig,
    train_sequences: SequenceType[SequenceLike],
    out: Path,
    val_sequences: SequenceType[SequenceLike] | None,
    resume: bool,
    progress: bool,
    stop_at: int | None,
    info: DistInfo,
    metadata: dict[str, Any],
) -> TrainResult:
    if config.batch_size % info.world_size:
        raise ValueError(f"batch_size {config.batch_size} is not divisible by WORLD_SIZE {info.world_size}")
    if config.num_threads > 0:
        limit_threads(config.num_threads)
    ckpt_path = out / CHECKPOINT
    if info.is_main:
        if ckpt_path.exists() and not resume:
            raise FileExistsError(f"{ckpt_path} exists: pass resume=True or choose another output directory")
        found = next(iter(sorted(out.iterdir())), None) if out.is_dir() else None
        if found is not None and not resume:  # a new training writes config.json and history.json: never over a user's
            raise OutputFolderError(f"{out} is not empty (it holds {found.name}): a new training needs a new or empty "
                                    "output directory; choose another one, or move its files away")
        if resume and not ckpt_path.exists():
            raise FileNotFoundError(f"nothing to resume: {ckpt_path} does not exist")
        prepare_output_dir(out)
    barrier(info)

    torch.manual_seed(config.seed)
    model = TrainingModel(config).to(info.device)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    scheduler = torch.optim.lr_scheduler.MultiStepLR(optimizer, milestones=[config.lr_drop_step], gamma=0.1)
    step = 0
    history: list[dict[str, float]] = []
    val_history: list[dict[str, float]] = []
    if resume:
        ckpt = load_checkpoint(ckpt_path, map_location=info.device)
        saved, wanted = ckpt.get("train_config"), config.to_dict()
        if not isinstance(saved, dict):
            got = "missing" if "train_config" not in ckpt else f"a {type(saved).__name__}, not a dict"
            raise DataFormatError(f"{ckpt_path}: cannot resume training from this checkpoint (entry 'train_config' is {got})")
        diff = config_differences(saved, wanted)
        if diff:
            shown = "; ".join(f"{k} {saved.get(k)!r} there, {wanted.get(k)!r} here" for k in diff)
            raise ValueError(f"resume=True with a different configuration than {ckpt_path} ({shown}): resume with the "
                             "values it was trained with, or train anew in another folder")
        try:  # a checkpoint with the right format tag can still lack or misshape an entry
            model.depth_net.load_state_dict(ckpt["depth_state"])
            model.pose_net.load_state_dict(ckpt["pose_state"])
            state = ckpt["training_state"]
            optimizer.load_state_dict(state["optimizer"])
            scheduler.load_state_dict(state["scheduler"])
            torch.set_rng_state(state["torch_rng"].cpu())
            step = int(ckpt["step"])
            history = list(ckpt["metadata"].get("history", []))
            val_history = list(ckpt["metadata"].get("val_history", []))
        except (KeyError, RuntimeError, TypeError, ValueError, AttributeError, IndexError) as e:
            # torch's first line only says that a state dict failed; the next ones name the weight
            said = " ".join(line.strip() for line in str(e).strip().splitlines()[:3])[:300]
            what = f"entry {e.args[0]!r} is missing" if isinstance(e, KeyError) else f"{type(e).__name__}: {said}"
            raise DataFormatError(f"{ckpt_path}: cannot resume training from this checkpoint ({what})") from None

    train_set = FrameTriplets(train_sequences, config.height, config.width)
    val_set = FrameTriplets(val_sequences, config.height, config.width) if val_sequences else None
    run_meta = {"seed": config.seed, "train_samples": len(train_set), "val_samples": len(val_set) if val_set else 0,
                "world_size": info.world_size, "torch": str(torch.__version__), **metadata}
    if info.is_main:
        write_json_atomic(out / CONFIG, {"config": config.to_dict(), "metadata": run_meta})

    ddp_model = wrap_model(model, info)
    model.train()

    def checkpoint() -> None:
        meta = {**run_meta, "history": history, "val_history": val_history}
        state = {"optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(), "torch_rng": torch.get_rng_state()}
        save_checkpoint(ckpt_path, model.depth_net, model.pose_net, step=step, train_config=config.to_dict(),
                        training_state=state, metadata=meta)
        write_json_atomic(out / HISTORY, {"train": history, "val": val_history})

    def validate() -> None:
        if val_set is not None:
            val_history.append({"step": step, **evaluate(model, val_set, config.batch_size, info.device)})

    end = config.steps if stop_at is None else min(stop_at, config.steps)
    bar = tqdm(total=config.steps, initial=step, disable=None if progress and info.is_main else True, desc="train", unit="step")
    rate = 0.0
    while step < end:
        t0 = time.perf_counter()
        idx = batch_indices(step, config.batch_size, len(train_set), config.seed)[info.rank :: info.world_size]
        batch = {k: v.to(info.device) for k, v in default_collate([train_set[k] for k in idx]).items()}
        terms = ddp_model(batch)
        optimizer.zero_grad(set_to_none=True)
        terms["total"].backward()
        lr = optimizer.param_groups[0]["lr"]  # the rate this step used
        optimizer.step()
        scheduler.step()
        step += 1
        loss = float(mean_over_ranks(terms["total"].detach(), info))
        dt = time.perf_counter() - t0
        rate = config.batch_size / dt if rate == 0 else 0.9 * rate + 0.1 * config.batch_size / dt
        bar.update(1)
        bar.set_postfix(loss=f"{loss:.4f}", img_s=f"{rate:.1f}")
        if step % config.log_every == 0 or step == end:
            history.append({"step": step, "lr": lr, "images_per_s": rate,
                            **{k: float(v.detach()) for k, v in terms.items()}, "total_mean_over_ranks": loss})
        if info.is_main:
            if config.val_every and step % config.val_every == 0 and step != config.steps:
                validate()
            if config.checkpoint_every and step % config.checkpoint_every == 0 and step != end:
                checkpoint()
    bar.close()
    if info.is_main:
        if step == config.steps:
            validate()
        checkpoint()
        if step == config.steps:
            save_checkpoint(out / NETWORKS, model.depth_net, model.pose_net, step=step, train_config=config.to_dict(),
                            metadata={**run_meta, "history": history, "val_history": val_history})
    barrier(info)
    return TrainResult(step=step, history=history, val_history=val_history, depth_net=model.depth_net,
                       pose_net=model.pose_net, out_dir=out, metadata=run_meta, is_main=info.is_main)
