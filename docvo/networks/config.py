"""Hyper-parameters of the Depth-CNN and the Pose-CNN (stored in every checkpoint; torch-free), and
the path of the shipped checkpoint.

:class:`DepthNetConfig` builds :class:`docvo.networks.depth_net.DepthNet`, :class:`PoseNetConfig`
builds :class:`docvo.networks.pose_net.PoseNet`; ``docvo.training.config`` and the CLI read them
without loading torch.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: The shipped networks (``make checkpoint``: street seeds 1-3 to train, 4 to validate; the demo's
#: seed 0 held out), package data of ``docvo.networks`` (in the wheel), as an absolute path beside
#: this module, so that ``docvo demo`` finds them from any working directory, installed or in the
#: checkout.  Here, torch-free, so that the CLI's defaults and help name it without loading torch.
SHIPPED_CHECKPOINT = str(Path(__file__).resolve().parent / "shipped" / "tiny_street" / "networks.pt")

#: How outputs name the shipped networks (a path that does not depend on where docvo is installed).
SHIPPED_CHECKPOINT_NAME = "docvo.networks:shipped/tiny_street/networks.pt"


@dataclass(frozen=True)
class DepthNetConfig:
    """Depth-CNN hyper-parameters (stored in every checkpoint).

    Attributes:
        width: channel multiplier of encoder and decoder.
        num_stages: encoder stages (1-4); the total stride is ``2^(num_stages + 1)``.
        blocks_per_stage: basic blocks per encoder stage.
        num_scales: output scales (finest first), at most ``num_stages + 1``.
        min_depth, max_depth: depth range in metres of the sigmoid disparity.
        height, width_px: input size the network was trained at; :meth:`docvo.networks.depth_net.DepthNet.predict` resizes to it.
    """

    width: float = 1.0
    num_stages: int = 4
    blocks_per_stage: int = 2
    num_scales: int = 4
    min_depth: float = 0.5
    max_depth: float = 80.0
    height: int = 192
    width_px: int = 640

    def __post_init__(self) -> None:
        if not 1 <= self.num_scales <= self.num_stages + 1:
            raise ValueError(f"num_scales must be in 1..num_stages + 1 = {self.num_stages + 1}, got {self.num_scales}")
        if not 0 < self.min_depth < self.max_depth:
            raise ValueError(f"need 0 < min_depth < max_depth, got {self.min_depth}, {self.max_depth}")
        stride = 2 ** (self.num_stages + 1)
        if self.height % stride or self.width_px % stride:
            raise ValueError(f"input size {self.height}x{self.width_px} must be a multiple of the stride {stride}")


#: Monodepth2's scaling of the pose decoder output.
POSE_SCALE = 0.01


@dataclass(frozen=True)
class PoseNetConfig:
    """Pose-CNN hyper-parameters (stored in every checkpoint).

    Attributes:
        width: channel multiplier of encoder and decoder.
        num_stages: encoder stages (1-4).
        blocks_per_stage: basic blocks per encoder stage.
        height, width_px: input size the network was trained at; :meth:`docvo.networks.pose_net.PoseNet.predict` resizes to it.
        rotation_scale, translation_scale: factors on the decoder's axis-angle (rad) and translation (m)
            outputs. Monodepth2 uses 0.01 for both; a larger translation factor lets a short training
            run reach metric speeds (a 1 m step needs a raw output of 100 at 0.01, which Adam at a
            small rate takes thousands of steps to grow).
    """

    width: float = 1.0
    num_stages: int = 4
    blocks_per_stage: int = 2
    height: int = 192
    width_px: int = 640
    rotation_scale: float = POSE_SCALE
    translation_scale: float = POSE_SCALE

    def __post_init__(self) -> None:
        if not (self.rotation_scale > 0 and self.translation_scale > 0):
            raise ValueError(f"rotation_scale and translation_scale must be > 0, got {self.rotation_scale}, {self.translation_scale}")
        stride = 2 ** (self.num_stages + 1)
        if self.height % stride or self.width_px % stride:
            raise ValueError(f"input size {self.height}x{self.width_px} must be a multiple of the stride {stride}")
