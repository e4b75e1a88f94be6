"""Checkpoints of the Depth-CNN and Pose-CNN that rebuild the models from the file alone.

A checkpoint is a ``torch.save`` dict (loadable with ``weights_only=True``)::

    format          "docvo-networks/1"
    depth_config    DepthNetConfig as a dict      depth_state   DepthNet.state_dict()
    pose_config     PoseNetConfig as a dict       pose_state    PoseNet.state_dict()
    step            optimiser steps taken
    train_config    the training configuration as a dict, or None
    training_state  optimiser / scheduler / RNG state for resuming, or None
    metadata        free-form dict (history, data, versions)

Writes are atomic: the file is written to a temporary name in the same directory and moved over
the target with ``os.replace``, so a crash never leaves a half-written checkpoint.
"""

from __future__ import annotations

import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import torch

from docvo.data.atomic import atomic_file
from docvo.errors import DataFormatError
from docvo.networks.config import DepthNetConfig, PoseNetConfig
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet

FORMAT = "docvo-networks/1"


def save_checkpoint(
    path: str | os.PathLike,
    depth_net: DepthNet,
    pose_net: PoseNet,
    *,
    step: int = 0,
    train_config: dict[str, Any] | None = None,
    training_state: dict[str, Any] | None = None,
    metadata: dict[str, Any] | None = None,
) -> Path:
    """Atomically write both networks, their configurations and optional training state to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "depth_config": asdict(depth_net.config),
        "depth_state": depth_net.state_dict(),
        "pose_config": asdict(pose_net.config),
        "pose_state": pose_net.state_dict(),
        "step": int(step),
        "train_config": train_config,
        "training_state": training_state,
        "metadata": metadata or {},
    }
    with atomic_file(path, "wb") as f:
        torch.save(payload, f)
    return path


def load_checkpoint(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Read a checkpoint dict (``weights_only=True``) and check its format."""
    try:
        ckpt = torch.load(Path(path), map_location=map_location, weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as e:  # torch raises UnpicklingError, RuntimeError, EOFError, ... for a non-checkpoint
        raise ValueError(f"{path}: not a readable torch checkpoint ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        found = ckpt.get("format") if isinstance(ckpt, dict) else type(ckpt).__name__
        raise ValueError(f"{path}: not a docvo network checkpoint (format {found!r}, expected {FORMAT!r})")
    for key in NETWORK_ENTRIES:
        if not isinstance(ckpt.get(key), dict):
            got = "missing" if key not in ckpt else f"a {type(ckpt[key]).__name__}, not a dict"
            raise DataFormatError(f"{path}: checkpoint entry {key!r} is {got}")
    return ckpt


#: The entries every checkpoint needs to rebuild its networks.
NETWORK_ENTRIES = ("depth_config", "depth_state", "pose_config", "pose_state")


def networks_from_checkpoint(ckpt: dict[str, Any], source: str | os.PathLike = "checkpoint") -> tuple[DepthNet, PoseNet]:
    """Rebuild ``(DepthNet, PoseNet)`` from a checkpoint dict (configs + weights), in train mode.
    An entry that does not fit (an unknown config field, a weight of the wrong shape or name) is a
    :class:`~docvo.errors.DataFormatError` naming ``source`` (the file) and the entry."""
    nets = []
    for name, net_cls, cfg_cls in (("depth", DepthNet, DepthNetConfig), ("pose", PoseNet, PoseNetConfig)):
        try:
            net = net_cls(cfg_cls(**ckpt[f"{name}_config"]))
        except (TypeError, ValueError) as e:
            raise DataFormatError(f"{source}: checkpoint entry '{name}_config' does not describe a network: {e}") from None
        try:
            net.load_state_dict(ckpt[f"{name}_state"])
        except (RuntimeError, KeyError, TypeError) as e:  # torch reports missing, unexpected and misshapen weights so
            first = str(e).strip().splitlines()
            raise DataFormatError(f"{source}: checkpoint entry '{name}_state' does not fit the network its "
                                  f"'{name}_config' describes: {' '.join(first[:3])[:400]}") from None
        nets.append(net)
    return nets[0], nets[1]


def load_networks(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> tuple[DepthNet, PoseNet]:
    """Pipeline hook: ``(DepthNet, PoseNet)`` in eval mode from a checkpoint file alone.

    Use ``depth_net.predict(image) -> (depth, explainability)`` and
    ``pose_net.predict(image_prev, image_cur) -> T_prev_cur``.
    """
    depth_net, pose_net = networks_from_checkpoint(load_checkpoint(path, map_location), path)
    return depth_net.eval(), pose_net.eval()
