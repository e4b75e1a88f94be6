"""Training configurations: one dataclass, two presets (``tiny`` for CPU tests, ``default``).

Everything that changes a training run is a field here, is written into every checkpoint and
``config.json`` beside the outputs, and must be the same when a run is resumed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, Literal

from docvo.networks.config import DepthNetConfig, PoseNetConfig

Supervision = Literal["self", "supervised"]
SUPERVISIONS: tuple[str, ...] = ("self", "supervised")

#: Where :func:`docvo.training.trainer.train` runs (``device=``): ``"auto"`` is CUDA where available.
DEVICES: tuple[str, ...] = ("cpu", "cuda", "auto")


@dataclass(frozen=True)
class TrainConfig:
    """A training run.

    Attributes:
        height, width: training resolution (images are resized to it, ``K`` scaled to match).
        depth, pose: network configurations; their input size must equal ``height x width``.
        supervision: ``"self"`` (photometric, as the paper) or ``"supervised"`` (the self-supervised
            loss plus L1 log-depth on the renderer's depth and L1 on the ground-truth ``(r, t)``).
        use_stereo: add the stereo partner as a photometric term of its own (gives metric scale).
        ssim_weight: ``w`` in ``w (1 - SSIM)/2 + (1 - w) L1`` (0.85).
        smooth_weight: edge-aware smoothness weight (Monodepth2: 1e-3), divided by ``2^s`` at scale ``s``.
        explain_reg_weight: SfM-Learner's explainability regulariser weight (0.2).
        depth_sup_weight, pose_sup_weight: weights of the supervised terms.
        steps: optimiser steps; batch_size: frames per step (over all processes).
        lr: Adam learning rate, dropped 10x for the last quarter of the steps (paper: 15 + 5 epochs).
        seed: seeds weights, data order and every random choice.
        checkpoint_every, val_every, log_every: periods in steps (0 = only at the end).
        num_threads: CPU threads per process for torch, numba and BLAS together
            (:func:`docvo.threads.limit_threads`; 0 = leave the libraries' defaults).
    """

    height: int = 192
    width: int = 640
    depth: DepthNetConfig = field(default_factory=DepthNetConfig)
    pose: PoseNetConfig = field(default_factory=PoseNetConfig)
    supervision: Supervision = "self"
    use_stereo: bool = True
    ssim_weight: float = 0.85
    smooth_weight: float = 1e-3
    explain_reg_weight: float = 0.2
    depth_sup_weight: float = 1.0
    pose_sup_weight: float = 1.0
    steps: int = 20000
    batch_size: int = 8
    lr: float = 1e-4
    seed: int = 0
    checkpoint_every: int = 1000
    val_every: int = 1000
    log_every: int = 10
    num_threads: int = 0

    def __post_init__(self) -> None:
        for name, net in (("depth", self.depth), ("pose", self.pose)):
            if (net.height, net.width_px) != (self.height, self.width):
                raise ValueError(
                    f"{name} network input {net.height}x{net.width_px} differs from the training size {self.height}x{self.width}"
                )
        if self.supervision not in SUPERVISIONS:
            raise ValueError(f"supervision must be one of {SUPERVISIONS}, got {self.supervision!r}")
        if self.steps < 1 or self.batch_size < 1:
            raise ValueError(f"steps and batch_size must be >= 1, got {self.steps}, {self.batch_size}")
        if self.num_threads < 0:
            raise ValueError(f"num_threads must be >= 0 (0 = the libraries' defaults), got {self.num_threads}")

    @property
    def lr_drop_step(self) -> int:
        """First step trained at ``lr / 10``: the last quarter of the steps."""
        return (3 * self.steps) // 4

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (nested network configs as dicts), JSON- and ``weights_only``-safe."""
        return asdict(self)

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "TrainConfig":
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        known = {f.name for f in fields(TrainConfig)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown TrainConfig fields: {sorted(unknown)}")
        d = dict(d)
        d["depth"] = DepthNetConfig(**d.get("depth", {}))
        d["pose"] = PoseNetConfig(**d.get("pose", {}))
        return TrainConfig(**d)


def sized(config: TrainConfig, height: int, width: int) -> TrainConfig:
    """``config`` at another training resolution (network input sizes follow)."""
    return replace(
        config,
        height=height,
        width=width,
        depth=replace(config.depth, height=height, width_px=width),
        pose=replace(config.pose, height=height, width_px=width),
    )


def tiny() -> TrainConfig:
    """CPU-sized: width 0.5, 3 encoder stages of one block (stride 16), 64x192 input, 3 scales,
    batch 4 (0.5 M depth + 0.6 M pose parameters), 2000 steps at lr 5e-4 (5x the paper's rate: the schedule is ~100x shorter than the
    paper's 20 epochs and starts from scratch instead of ImageNet weights; the 10x drop for the
    last quarter is kept).  A step takes about 0.5 s on one (shared) CPU core.

    The Pose-CNN's translation output is scaled by 0.1 instead of Monodepth2's 0.01: at 0.01 a
    1 m/frame street drive was still predicted at about 0.1 m after 1000 steps (translation RMSE
    0.88 m), at 0.1 the RMSE is 0.06 m after 400 steps (held-out street, same data and seed).
    """
    H, W = 64, 192
    return TrainConfig(
        height=H,
        width=W,
        depth=DepthNetConfig(width=0.5, num_stages=3, blocks_per_stage=1, num_scales=3, height=H, width_px=W),
        pose=PoseNetConfig(width=0.5, num_stages=3, blocks_per_stage=1, height=H, width_px=W, translation_scale=0.1),
        steps=2000,
        batch_size=4,
        lr=5e-4,
        checkpoint_every=250,
        val_every=250,
    )


def default() -> TrainConfig:
    """As the paper / Monodepth2: full ResNet-18 widths, 4 scales, 192x640, batch 8, lr 1e-4."""
    return TrainConfig()


PRESETS = {"tiny": tiny, "default": default}


def preset(name: str) -> TrainConfig:
    """A preset by name (``"tiny"`` or ``"default"``)."""
    if name not in PRESETS:
        raise ValueError(f"unknown config {name!r}; choose one of {sorted(PRESETS)}")
    return PRESETS[name]()
