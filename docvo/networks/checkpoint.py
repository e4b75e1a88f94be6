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
    return ckpt


def networks_from_checkpoint(ckpt: dict[str, Any]) -> tuple[DepthNet, PoseNet]:
    """Rebuild ``(DepthNet, PoseNet)`` from a checkpoint dict (configs + weights), in train mode."""
    depth_net = DepthNet(DepthNetConfig(**ckpt["depth_config"]))
    depth_net.load_state_dict(ckpt["depth_state"])
    pose_net = PoseNet(PoseNetConfig(**ckpt["pose_config"]))
    pose_net.load_state_dict(ckpt["pose_state"])
    return depth_net, pose_net


def load_networks(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> tuple[DepthNet, PoseNet]:
    """Pipeline hook: ``(DepthNet, PoseNet)`` in eval mode from a checkpoint file alone.

    Use ``depth_net.predict(image) -> (depth, explainability)`` and
    ``pose_net.predict(image_prev, image_cur) -> T_prev_cur``.
    """
    depth_net, pose_net = networks_from_checkpoint(load_checkpoint(path, map_location))
    return depth_net.eval(), pose_net.eval()
