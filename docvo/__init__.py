"""docvo: Deep Online Correction (DOC, DOC+) of monocular visual odometry, with a rendered testbed.

Layers, lowest first: each imports only layers listed before it (the table: ``docvo/layers.py``;
the rules: docs/CONVENTIONS.md, "Layers"):

    geometry/    SO(3)/SE(3) on the paper's pose vector (r, t), pinhole camera, inverse warp, point clouds
    correction/  DOCConfig, the DOC/DOC+ problem and energy, Adam / Gauss-Newton / LM, numba kernels
    metrics/     KITTI RTE/RRE, ATE, RPE (as the devkit and evo), alignment, timestamp association
    synthetic/   renderer-free analytic scenes
    data/        every file format and dataset layout (KITTI, TUM RGB-D, EuRoC, trajectories)
    networks/    Depth-CNN, Pose-CNN and their checkpoint files
    viz/         figures
    vo/          pipeline, pose and depth sources, experiments and their outputs
    training/    self-supervised training of the networks
    study/       convergence studies
    testing/     hypothesis strategies and dataset writers for tests
    cli/         the ``docvo`` command

The names below are the public API. Each is imported from its module on first use, so ``import
docvo`` stays cheap; ``from docvo import refine_pair`` and ``docvo.refine_pair`` both work.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_API: dict[str, str] = {
    # geometry
    "so3_exp": "docvo.geometry.so3", "so3_log": "docvo.geometry.so3",
    "pose_exp": "docvo.geometry.se3", "pose_log": "docvo.geometry.se3", "pose_inverse": "docvo.geometry.se3",
    "pose_compose": "docvo.geometry.se3", "relative_pose_error": "docvo.geometry.se3",
    "scale_intrinsics": "docvo.geometry.camera", "inverse_warp": "docvo.geometry.warp",
    # correction
    "DOCConfig": "docvo.correction.config", "refine_pair": "docvo.correction.refine",
    "refine_triplet": "docvo.correction.refine", "CorrectionResult": "docvo.correction.results",
    "TripletResult": "docvo.correction.results",
    # the method interface: any pose-correction method, docvo's own included
    "PairInput": "docvo.correction.method_interface", "TripletInput": "docvo.correction.method_interface",
    "MethodResult": "docvo.correction.method_interface", "PoseCorrectionMethod": "docvo.correction.method_interface",
    "MethodError": "docvo.correction.method_interface", "DOCMethod": "docvo.correction.doc_methods",
    "DOCPlusMethod": "docvo.correction.doc_methods", "make_method": "docvo.vo.method_registry",
    "register_method": "docvo.vo.method_registry",
    # metrics
    "evaluate": "docvo.metrics.trajectory", "EvaluationResult": "docvo.metrics.trajectory",
    "kitti_segments": "docvo.metrics.trajectory", "ate_rmse": "docvo.metrics.trajectory",
    "default_segment_lengths": "docvo.metrics.trajectory", "align_trajectory": "docvo.metrics.alignment",
    "associate_timestamps": "docvo.metrics.association",
    # data
    "DataFormatError": "docvo.errors", "open_sequence": "docvo.data.layouts", "Sequence": "docvo.data.sequence",
    "read_kitti": "docvo.data.trajectory_files", "read_tum": "docvo.data.trajectory_files",
    "write_kitti": "docvo.data.trajectory_files", "write_tum": "docvo.data.trajectory_files",
    # vo
    "run_sequence": "docvo.vo.pipeline", "RunResult": "docvo.vo.pipeline", "run_experiment": "docvo.vo.experiment",
    "ExperimentSettings": "docvo.vo.settings", "PoseNoise": "docvo.vo.settings",
    "NoisyGroundTruthPoses": "docvo.vo.pose_sources", "TrajectoryFilePoses": "docvo.vo.pose_sources",
    "NetworkPoses": "docvo.vo.pose_sources", "GroundTruthDepth": "docvo.vo.depth_sources",
    "NoisyGroundTruthDepth": "docvo.vo.depth_sources", "DirectoryDepth": "docvo.vo.depth_sources",
    "NetworkDepth": "docvo.vo.depth_sources",
    # networks and training
    "DepthNet": "docvo.networks.depth_net", "PoseNet": "docvo.networks.pose_net",
    "load_networks": "docvo.networks.checkpoint", "train": "docvo.training.trainer",
    "TrainConfig": "docvo.training.config",
    # studies and renderer-free scenes
    "run_preset": "docvo.study.registry", "two_planes": "docvo.synthetic.planes",
    "render_planes": "docvo.synthetic.planes",
    "default_intrinsics": "docvo.synthetic.planes", "corridor_sequence": "docvo.synthetic.corridor",
    # testing a method on rendered problems
    "rendered_pairs": "docvo.testing.rendered", "rendered_sequence": "docvo.testing.rendered",
}

__all__ = sorted(_API)


def __getattr__(name: str) -> Any:
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'docvo' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # the next lookup is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
