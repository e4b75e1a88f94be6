"""KITTI and TUM trajectory files: round trips, exchange with evo, atomic writes, malformed input."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from evo.core.trajectory import PosePath3D, PoseTrajectory3D
from evo.tools import file_interface
from scipy.spatial.transform import Rotation

from docvo.data.trajectory_files import (
    TrajectoryFileError, read_kitti, read_trajectory_stamped, read_tum, write_kitti, write_tum,
)
from docvo.errors import DataFormatError


def random_poses(seed: int, n: int = 25) -> np.ndarray:
    rng = np.random.default_rng(seed)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    poses[:, :3, 3] = rng.normal(scale=100.0, size=(n, 3))
    poses[0] = np.eye(4)
    return poses


def stamps(n: int) -> np.ndarray:
    return 1_600_000_000.0 + np.arange(n) / 10.0 + 1e-4


@pytest.mark.parametrize("seed", range(3))
def test_kitti_written_by_docvo_reads_identically_in_evo(tmp_path: Path, seed: int) -> None:
    poses = random_poses(seed)
    write_kitti(tmp_path / "est.txt", poses)
    evo_poses = np.stack(file_interface.read_kitti_poses_file(str(tmp_path / "est.txt")).poses_se3)
    np.testing.assert_array_equal(evo_poses, poses)
    np.testing.assert_array_equal(read_kitti(tmp_path / "est.txt"), poses)


def test_kitti_file_is_byte_identical_to_evo_output(tmp_path: Path) -> None:
    poses = random_poses(3)
    write_kitti(tmp_path / "ours.txt", poses)
    file_interface.write_kitti_poses_file(str(tmp_path / "evo.txt"), PosePath3D(poses_se3=list(poses)))
    assert (tmp_path / "ours.txt").read_bytes() == (tmp_path / "evo.txt").read_bytes()


def test_kitti_written_by_evo_reads_identically(tmp_path: Path) -> None:
    poses = random_poses(4)
    file_interface.write_kitti_poses_file(str(tmp_path / "evo.txt"), PosePath3D(poses_se3=list(poses)))
    np.testing.assert_array_equal(read_kitti(tmp_path / "evo.txt"), poses)


@pytest.mark.parametrize("seed", range(3))
def test_tum_written_by_docvo_reads_identically_in_evo(tmp_path: Path, seed: int) -> None:
    poses, t = random_poses(seed), stamps(25)
    write_tum(tmp_path / "est.tum", t, poses)
    traj = file_interface.read_tum_trajectory_file(str(tmp_path / "est.tum"))
    np.testing.assert_array_equal(traj.timestamps, t)
    np.testing.assert_allclose(np.stack(traj.poses_se3), poses, rtol=0, atol=1e-12)
    read_t, read_poses = read_tum(tmp_path / "est.tum")
    np.testing.assert_array_equal(read_t, t)
    np.testing.assert_allclose(read_poses, poses, rtol=0, atol=1e-12)


def test_tum_written_by_evo_reads_identically(tmp_path: Path) -> None:
    poses, t = random_poses(5), stamps(25)
    traj = PoseTrajectory3D(poses_se3=list(poses), timestamps=t)
    file_interface.write_tum_trajectory_file(str(tmp_path / "evo.tum"), traj)
    read_t, read_poses = read_tum(tmp_path / "evo.tum")
    np.testing.assert_array_equal(read_t, t)
    np.testing.assert_allclose(read_poses, poses, rtol=0, atol=1e-12)
    # Same numbers in the same columns as evo writes (quaternions up to sign).
    write_tum(tmp_path / "ours.tum", t, poses)
    ours, theirs = np.loadtxt(tmp_path / "ours.tum"), np.loadtxt(tmp_path / "evo.tum")
    np.testing.assert_array_equal(ours[:, :4], theirs[:, :4])
    sign = np.sign(np.sum(ours[:, 4:] * theirs[:, 4:], axis=1, keepdims=True))
    np.testing.assert_allclose(ours[:, 4:], sign * theirs[:, 4:], rtol=0, atol=1e-12)
    assert (ours[:, 7] >= 0).all()


def test_reader_accepts_what_evo_accepts_and_unnormalised_quaternions(tmp_path: Path) -> None:
    path = tmp_path / "t.tum"
    path.write_bytes(
        "\ufeff# timestamp tx ty tz qx qy qz qw\n0.0 1 2 3 0 0 0 2\n\n0.1  4 5 6\t0 0 0.5 0.5\n".encode("utf-8")
    )
    t, poses = read_tum(path)
    np.testing.assert_array_equal(t, [0.0, 0.1])
    np.testing.assert_allclose(poses[0], np.array([[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1.0]]), atol=1e-15)
    np.testing.assert_allclose(poses[1, :3, :3], Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix(), atol=1e-15)


def test_write_replaces_atomically_and_leaves_no_temporary_file(tmp_path: Path) -> None:
    path = tmp_path / "traj.txt"
    write_kitti(path, random_poses(0))
    write_kitti(path, random_poses(1, n=3))
    np.testing.assert_array_equal(read_kitti(path), random_poses(1, n=3))
    assert sorted(os.listdir(tmp_path)) == ["traj.txt"]


def test_failed_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "traj.txt"
    write_kitti(path, random_poses(0))
    before = path.read_bytes()

    def failing_replace(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(TrajectoryFileError, match="traj.txt: cannot write"):
        write_kitti(path, random_poses(1))
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["traj.txt"]


def test_invalid_poses_are_not_written(tmp_path: Path) -> None:
    poses = random_poses(0)
    poses[2, 0, 0] = np.nan
    with pytest.raises(ValueError, match="pose 2 has non-finite"):
        write_kitti(tmp_path / "x.txt", poses)
    with pytest.raises(ValueError, match="timestamps"):
        write_tum(tmp_path / "x.tum", stamps(3), random_poses(0))
    assert not os.listdir(tmp_path)


KITTI_OK = "1 0 0 0 0 1 0 0 0 0 1 0\n"
MALFORMED = {
    "kitti wrong column count": ("kitti", KITTI_OK + "# comment\n1 0 0 0 0 1 0 0 0 0 1\n", ":3: KITTI trajectory lines have 12"),
    "kitti not a number": ("kitti", KITTI_OK + "1 0 0 x 0 1 0 0 0 0 1 0\n", ":2: not a number"),
    "kitti nan": ("kitti", "1 0 0 nan 0 1 0 0 0 0 1 0\n", ":1: non-finite"),
    "kitti non-rigid": ("kitti", KITTI_OK + KITTI_OK + "2 0 0 0 0 1 0 0 0 0 1 0\n", ":3: KITTI pose has a non-rigid"),
    "kitti empty": ("kitti", "# only a comment\n", "has no poses"),
    "tum wrong column count": ("tum", "0 0 0 0 0 0 0 1 5\n", ":1: TUM trajectory lines have 8"),
    "tum zero quaternion": ("tum", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 0\n", ":2: zero quaternion"),
    "tum inf": ("tum", "inf 0 0 0 0 0 0 1\n", ":1: non-finite"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_file_error_names_file_and_line(tmp_path: Path, case: str) -> None:
    kind, text, message = MALFORMED[case]
    path = tmp_path / "bad.txt"
    path.write_text(text)
    reader = read_kitti if kind == "kitti" else read_tum
    with pytest.raises(TrajectoryFileError, match=f"bad.txt{message}" if message.startswith(":") else message) as info:
        reader(path)
    assert str(path) in str(info.value)


def test_missing_file_is_a_trajectory_file_error(tmp_path: Path) -> None:
    with pytest.raises(TrajectoryFileError, match="missing.txt: cannot read KITTI"):
        read_kitti(tmp_path / "missing.txt")


def test_trajectory_file_error_is_a_data_format_error() -> None:
    assert issubclass(TrajectoryFileError, DataFormatError)


def test_stamped_reader_tells_kitti_from_tum_by_columns(tmp_path: Path) -> None:
    """KITTI: no stamps; TUM: its stamps; neither: an error naming the file, the line and both
    formats' column counts; a TUM file's own defect is reported as the TUM reader's (a NaN was
    reported as "KITTI trajectory lines have 12 numbers")."""
    poses = random_poses(0, 4)
    write_kitti(tmp_path / "k.txt", poses)
    write_tum(tmp_path / "t.txt", stamps(4), poses)
    t_k, P_k = read_trajectory_stamped(tmp_path / "k.txt")
    t_t, P_t = read_trajectory_stamped(tmp_path / "t.txt")
    assert t_k is None and np.array_equal(P_k, poses)
    assert np.array_equal(t_t, stamps(4)) and np.allclose(P_t, poses, atol=1e-12)
    (tmp_path / "bad.txt").write_text("1 2 3\n")
    with pytest.raises(TrajectoryFileError, match="bad.txt:1: 3 numbers on a line; a KITTI trajectory has 12 a line, a TUM trajectory 8"):
        read_trajectory_stamped(tmp_path / "bad.txt")
    lines = (tmp_path / "t.txt").read_text().splitlines()
    for defect, values, message in (("nan", "nan", "t2.txt:2: non-finite value in TUM trajectory line"),
                                    ("zero quaternion", "0 0 0 0", "t2.txt:2: zero quaternion in TUM trajectory line")):
        fields = lines[1].split()
        fields[4:] = values.split() if defect != "nan" else [fields[4], "nan", *fields[6:]]
        (tmp_path / "t2.txt").write_text("\n".join([lines[0], " ".join(fields), *lines[2:]]) + "\n")
        with pytest.raises(TrajectoryFileError, match=message):
            read_trajectory_stamped(tmp_path / "t2.txt")
