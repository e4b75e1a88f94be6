"""Initial-pose sources: relative poses and chaining, the seeded noise model, trajectory files."""

import numpy as np
import pytest

from docvo.data.trajectory_files import TrajectoryFileError, write_kitti, write_tum
from docvo.geometry.trajectory import chain_poses, rebase_to_first, relative_poses
from docvo.vo.pipeline import run_sequence
from docvo.vo.pose_sources import NoisyGroundTruthPoses, TrajectoryFilePoses, pose_source_from_spec
from docvo.vo.settings import PoseNoise


def test_chain_inverts_relative(corridor):
    np.testing.assert_allclose(chain_poses(relative_poses(corridor.poses)), rebase_to_first(corridor.poses), atol=1e-12)


def test_noise_model_is_seeded_and_biased(corridor):
    a = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=3)
    b = NoisyGroundTruthPoses(corridor.poses, PoseNoise(), seed=3)
    np.testing.assert_array_equal(a.poses, b.poses)
    biased = NoisyGroundTruthPoses(corridor.poses, PoseNoise(0.1, 0.0, 0.0))
    np.testing.assert_allclose(biased.poses[:, :3, 3], 1.1 * biased.ground_truth[:, :3, 3])


def test_trajectory_file_init(corridor, tmp_path):
    path = tmp_path / "init.txt"
    write_kitti(path, rebase_to_first(corridor.poses))
    src = pose_source_from_spec(f"file:{path}", None, len(corridor), PoseNoise(), 0)
    assert isinstance(src, TrajectoryFilePoses)
    r = run_sequence(corridor, "none", None, src, progress=False)
    np.testing.assert_allclose(r.poses, rebase_to_first(corridor.poses), atol=1e-9)
    with pytest.raises(ValueError, match="unknown initial pose source"):
        pose_source_from_spec("posenet", corridor.poses, len(corridor), PoseNoise(), 0)
    with pytest.raises(ValueError, match="has 12 poses, the sequence has 20"):
        TrajectoryFilePoses(path, 20)


def test_trajectory_file_init_pairs_tum_poses_by_timestamp(corridor, tmp_path):
    """A TUM file at twice the frame rate, 2 ms late, with decoys between the frames: each frame takes
    the pose nearest in time, not the next line; a frame with no pose near it is named."""
    times = 0.1 * np.arange(len(corridor))
    poses = rebase_to_first(corridor.poses)
    decoys = poses.copy()
    decoys[:, :3, 3] += 1.0
    stamps = np.concatenate([times + 0.002, times + 0.05])
    order = np.argsort(stamps)
    path = tmp_path / "init.tum.txt"
    write_tum(path, stamps[order], np.concatenate([poses, decoys])[order])
    src = pose_source_from_spec(f"file:{path}", None, len(corridor), PoseNoise(), 0, times=times)
    assert src.describe()["paired_by"] == "timestamp"
    r = run_sequence(corridor, "none", None, src, progress=False)
    np.testing.assert_allclose(r.poses, poses, atol=1e-9)
    # Without the frame times the same file is read line by line (and the decoys come in).
    by_line = pose_source_from_spec(f"file:{path}", None, len(corridor), PoseNoise(), 0)
    assert by_line.describe()["paired_by"] == "line"
    assert not np.allclose(run_sequence(corridor, "none", None, by_line, progress=False).poses, poses, atol=1e-3)
    late = times.copy()
    late[3] += 0.02
    with pytest.raises(TrajectoryFileError, match=r"no pose within 0.01 s of frame 3 \(t = 0.320000 s\)"):
        TrajectoryFilePoses(path, len(corridor), times=late)
