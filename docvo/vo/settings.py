"""Settings of a run, torch-free (the CLI derives its defaults from them): :class:`PoseNoise`, the
``gt-noisy`` initial-pose model of :class:`docvo.vo.pose_sources.NoisyGroundTruthPoses`, and
:class:`ExperimentSettings`, everything :func:`docvo.vo.experiment.run_experiment` depends on.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from docvo.correction.config import DOCConfig
from docvo.metrics.alignment import AlignMethod
from docvo.vo.default_rows import METHODS


@dataclass(frozen=True)
class PoseNoise:
    """Noise model of :class:`docvo.vo.pose_sources.NoisyGroundTruthPoses` (see that module's docstring).

    Attributes:
        scale_bias: relative translation scale error (0.05: every translation 5 % too long).
        rotation_deg: standard deviation of the rotation noise per axis, degrees per frame.
        translation_m: standard deviation of the translation noise per axis, metres per frame.
    """

    scale_bias: float = 0.05
    rotation_deg: float = 0.15
    translation_m: float = 0.02

    def __post_init__(self) -> None:
        if not np.isfinite(self.scale_bias) or self.scale_bias <= -1:
            raise ValueError(f"scale_bias must be finite and > -1, got {self.scale_bias}")
        for name in ("rotation_deg", "translation_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v}")


@dataclass(frozen=True)
class ExperimentSettings:
    """Everything a run depends on (written to ``metrics.json``).

    Attributes:
        methods: any of ``none``, ``doc``, ``doc+``, in order.
        depth: ``gt``, ``noisy``, ``dir:PATH`` (:mod:`docvo.vo.depth_sources`) or ``network``.
        checkpoint: networks checkpoint (``docvo train`` output) for ``network`` depth or poses.
        depth_sigma, depth_scale_bias: the ``noisy`` depth model.
        init: ``gt-noisy``, ``file:PATH`` (:mod:`docvo.vo.pose_sources`) or ``network``.
        pose_noise: the ``gt-noisy`` model.
        config: correction settings.
        seed: seed of every noise model.
        frames: use the first ``frames`` frames (None = all).
        working_size: ``(W, H)`` to resize to (None = stored size).
        segment_lengths: KITTI segment lengths (m); None = :func:`docvo.metrics.trajectory.default_segment_lengths`.
        alignment: ATE alignment.
        error_map_frames: how many evenly spaced frames get Fig. 3 error maps.
        map_stride, map_max_depth: point-cloud subsampling (pixels) and depth cut-off (m).
        checkpoint_every: trajectory rewrite period (frames).
        progress: progress bars.
    """

    methods: tuple[str, ...] = METHODS
    depth: str = "gt"
    checkpoint: str | None = None
    depth_sigma: float = 0.05
    depth_scale_bias: float = 0.0
    init: str = "gt-noisy"
    pose_noise: PoseNoise = field(default_factory=PoseNoise)
    config: DOCConfig = field(default_factory=DOCConfig)
    seed: int = 0
    frames: int | None = None
    working_size: tuple[int, int] | None = None
    segment_lengths: tuple[float, ...] | None = None
    alignment: AlignMethod = "se3"
    error_map_frames: int = 3
    map_stride: int = 8
    map_max_depth: float = 30.0
    checkpoint_every: int = 10
    progress: bool = True

    def __post_init__(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS and ":" not in m]
        if unknown or not self.methods:
            raise ValueError(f"unknown method(s) {unknown}; choose from {', '.join(METHODS)} or give an import path "
                             f"package.module:Name or path/to/file.py:Name (docvo.correction.method_interface)")
        if len(set(self.methods)) != len(self.methods):
            raise ValueError(f"a method is listed twice: {list(self.methods)}")
        # Checked here, before any frame is processed (they used to fail only after the whole run).
        if self.error_map_frames < 0:
            raise ValueError(f"error_map_frames must be >= 0, got {self.error_map_frames}")
        if self.map_stride < 1:
            raise ValueError(f"map_stride must be >= 1, got {self.map_stride}")
        if self.checkpoint_every < 1:
            raise ValueError(f"checkpoint_every must be >= 1, got {self.checkpoint_every}")
        if self.segment_lengths is not None:
            lengths = [float(x) for x in self.segment_lengths]
            if not lengths or not all(0 < x < float("inf") for x in lengths) or len(set(lengths)) != len(lengths):
                raise ValueError(f"segment_lengths must be distinct positive finite numbers, got {lengths}")

    def to_dict(self) -> dict:
        return asdict(self)
