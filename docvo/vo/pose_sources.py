"""Sources of the initial relative pose ``T_prev_cur`` (the Pose-CNN's role in the paper).

A source gives, for frame ``i >= 1``, the 4x4 float64 transform ``T_{i-1<-i}`` mapping points of
frame ``i`` into frame ``i-1`` (docs/CONVENTIONS.md: ``T_w_cur = T_w_prev @ T_prev_cur``).  Sources:

* :class:`NoisyGroundTruthPoses`: ground truth corrupted by a seeded model of a drifting pose
  network (:class:`docvo.vo.settings.PoseNoise`): the translation is scaled by ``1 + scale_bias`` (a network's scale
  bias, the main cause of drift), then every frame gets independent Gaussian rotation noise
  (``rotation_deg`` per axis, applied in the current frame: ``R' = R exp(w)``) and translation noise
  (``translation_m`` per axis).  The defaults (5 % scale bias, 0.15 deg, 2 cm) give a KITTI-like
  drift of a few metres over a 100-200 m street at ~1 m per frame.  The noise of all frames is drawn
  once from ``seed``, so every method of a run starts from the same initial poses.
* :class:`TrajectoryFilePoses`: relative poses of a trajectory file (KITTI or TUM), e.g. the output
  of another VO system.
* :class:`NetworkPoses`: a hook for a pose network, any callable
  ``(image_prev, image_cur) -> T_prev_cur`` on ``(1, 3, H, W)`` float32 tensors in [0, 1].
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation
from torch import Tensor

from docvo.data.trajectory_files import TrajectoryFileError, read_trajectory_stamped
from docvo.geometry.trajectory import Trajectory, check_poses, relative_poses
from docvo.metrics.association import DEFAULT_MAX_DIFF_S, nearest_within
from docvo.vo.settings import PoseNoise


class PoseSource(Protocol):
    """Gives the initial ``T_prev_cur`` of frame ``i`` (``i >= 1``) and describes itself for metadata."""

    def relative_pose(self, i: int, image_prev: Tensor, image_cur: Tensor) -> NDArray[np.float64]: ...

    def describe(self) -> dict[str, Any]: ...


class NoisyGroundTruthPoses:
    """Ground-truth relative poses with a seeded drifting-network noise model.

    Args:
        poses_w_c: ground-truth ``T_w_c (N, 4, 4)``.
        noise: :class:`docvo.vo.settings.PoseNoise` (documented defaults).
        seed: seed of the noise (``numpy.random.default_rng``).
    """

    def __init__(self, poses_w_c: NDArray[np.float64], noise: PoseNoise = PoseNoise(), seed: int = 0) -> None:
        self.noise, self.seed = noise, int(seed)
        self.ground_truth = Trajectory(poses_w_c, name="ground-truth poses").relative()
        rng = np.random.default_rng(self.seed)
        M = len(self.ground_truth)
        w = rng.normal(0.0, np.deg2rad(noise.rotation_deg), (M, 3))
        e = rng.normal(0.0, noise.translation_m, (M, 3))
        self.poses = self.ground_truth.copy()
        self.poses[:, :3, :3] = self.ground_truth[:, :3, :3] @ Rotation.from_rotvec(w).as_matrix()
        self.poses[:, :3, 3] = (1.0 + noise.scale_bias) * self.ground_truth[:, :3, 3] + e

    def relative_pose(self, i: int, image_prev: Tensor | None = None, image_cur: Tensor | None = None) -> NDArray[np.float64]:
        return self.poses[i - 1].copy()

    def describe(self) -> dict[str, Any]:
        return {"source": "gt-noisy", "seed": self.seed, **asdict(self.noise)}


class TrajectoryFilePoses:
    """Relative poses between the poses of a KITTI or TUM trajectory file that belong to consecutive frames.

    A TUM file, given the sequence's frame ``times`` (seconds), is paired with the frames by nearest
    timestamp within ``max_diff`` (every frame needs one; the file may hold more poses, or other
    rates); otherwise the file's lines are the frames, in order.
    """

    def __init__(self, path: str | Path, n_frames: int | None = None, times: ArrayLike | None = None,
                 max_diff: float = DEFAULT_MAX_DIFF_S) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such trajectory file")
        stamps, poses = read_trajectory_stamped(self.path)
        self.paired_by = "line"
        if stamps is not None and times is not None:
            frame_times = np.asarray(times, dtype=np.float64)[:n_frames]
            i_frame, i_pose = nearest_within(frame_times, stamps, max_diff)
            if i_frame.size < frame_times.size:
                first = int(np.setdiff1d(np.arange(frame_times.size), i_frame)[0])
                raise TrajectoryFileError(
                    f"{self.path}: no pose within {max_diff:g} s of frame {first} (t = {frame_times[first]:.6f} s); "
                    f"the file spans {stamps.min():.6f}..{stamps.max():.6f} s")
            poses, self.paired_by = poses[i_pose], "timestamp"
        elif n_frames is not None and len(poses) < n_frames:
            raise TrajectoryFileError(f"{self.path}: has {len(poses)} poses, the sequence has {n_frames} frames")
        self.poses = relative_poses(poses)

    def relative_pose(self, i: int, image_prev: Tensor | None = None, image_cur: Tensor | None = None) -> NDArray[np.float64]:
        return self.poses[i - 1].copy()

    def describe(self) -> dict[str, Any]:
        return {"source": "file", "path": str(self.path), "paired_by": self.paired_by}


class NetworkPoses:
    """Hook for a pose network: ``network(image_prev, image_cur)`` returns ``T_prev_cur``.

    Images are ``(1, 3, H, W)`` float32 tensors in [0, 1] at the working resolution; the result may be
    a ``(4, 4)`` or ``(1, 4, 4)`` tensor or array and must be a finite rigid transform.
    """

    def __init__(self, network: Callable[[Tensor, Tensor], Any], name: str = "network") -> None:
        self.network, self.name = network, name

    def relative_pose(self, i: int, image_prev: Tensor, image_cur: Tensor) -> NDArray[np.float64]:
        T = self.network(image_prev, image_cur)
        T = T.detach().cpu().numpy() if isinstance(T, Tensor) else np.asarray(T)
        what = f"{self.name} pose of frame {i}"
        if T.shape not in ((4, 4), (1, 4, 4)):
            raise ValueError(f"{what}: expected a (4, 4) or (1, 4, 4) transform, got {type(T).__name__} of shape {T.shape}")
        return check_poses(np.asarray(T, dtype=np.float64).reshape(1, 4, 4), what)[0]

    def describe(self) -> dict[str, Any]:
        return {"source": "network", "name": self.name}


POSE_SPECS = "gt-noisy | file:PATH"


def pose_source_from_spec(spec: str, poses_w_c: NDArray[np.float64] | None, n_frames: int, noise: PoseNoise, seed: int,
                          times: ArrayLike | None = None) -> PoseSource:
    """Build a source from its spec (``ExperimentSettings.init``): ``gt-noisy`` or ``file:PATH`` (KITTI,
    or TUM paired with the frame ``times`` when given)."""
    if spec == "gt-noisy":
        if poses_w_c is None:
            raise ValueError("init='gt-noisy' needs ground-truth poses, and this sequence has none; use init='file:PATH'")
        return NoisyGroundTruthPoses(poses_w_c, noise, seed)
    if spec.startswith("file:"):
        return TrajectoryFilePoses(spec[len("file:"):], n_frames, times)
    raise ValueError(f"unknown initial pose source {spec!r}; choose {POSE_SPECS}")
