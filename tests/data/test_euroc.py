"""EuRoC MAV sequences load as pipeline sequences: cam0 frames inside the ground truth's span, poses
interpolated at the frame times and moved from body to camera, grey images in three channels,
undistortion, clear errors, and `docvo run` on them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from docvo.cli import main
from docvo.data.euroc import EurocSequence, load_euroc
from docvo.errors import DataFormatError
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import euroc_groundtruth_line, euroc_sensor_yaml, write_euroc as write_layout
from docvo.data.trajectory_files import read_tum

N, SIZE, DT_NS = 6, (64, 48), 50_000_000  # 20 Hz


def _T_b_c() -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec([0.02, -0.03, 1.5]).as_matrix()
    T[:3, 3] = [-0.02, 0.06, 0.01]
    return T


def write_euroc(root: Path, dist=(0.0, 0.0, 0.0, 0.0)) -> dict:
    """The analytic corridor as a EuRoC sequence: grey cam0 at 20 Hz, a rotated and shifted T_BS, body
    ground truth at the frame times from frame 1 on (frame 0 precedes it) in a mocap world."""
    seq = corridor_sequence(N, SIZE, seed=0)
    world = np.eye(4)
    world[:3, 3] = [4.0, 1.0, -0.5]
    made = write_layout(seq, root, T_b_c=_T_b_c(), distortion=dist, world_from_first=world)
    return {**made, "seq": seq, "t": made["times_ns"]}


def test_frames_poses_images(tmp_path):
    made = write_euroc(tmp_path / "MH_01_easy")
    eu = EurocSequence(tmp_path / "MH_01_easy")
    assert len(eu) == N - 1 and eu.size == SIZE and eu.meta["fps"] == 20.0
    np.testing.assert_allclose(eu.times, made["t"][1:] * 1e-9, rtol=0, atol=1e-9)
    np.testing.assert_allclose(eu.K, made["seq"].K)
    want = np.linalg.inv(made["seq"].poses[1]) @ made["seq"].poses[1:]
    np.testing.assert_allclose(eu.poses, want, atol=1e-9)
    np.testing.assert_array_equal(eu.image(0), made["greys"][1])
    assert eu.depth(0) is None and eu.explainable_mask(0) is None and not eu.meta["undistorted"]
    assert len(EurocSequence(tmp_path / "MH_01_easy" / "mav0")) == N - 1  # mav0/ itself works too


def test_pose_between_samples_is_interpolated(tmp_path):
    """Between two samples a quarter of the way: position linear, rotation slerp (22.5 of 90 deg)."""
    made = write_euroc(tmp_path / "s")
    t = made["t"]
    T1 = np.eye(4)
    T1[:3, :3] = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    T1[:3, 3] = [4.0, 0.0, 0.0]
    gt = tmp_path / "s/mav0/state_groundtruth_estimate0/data.csv"
    gt.write_text(euroc_groundtruth_line(int(t[0]), np.eye(4)) + "\n" + euroc_groundtruth_line(int(t[0] + 4 * DT_NS), T1) + "\n")
    eu = EurocSequence(tmp_path / "s", max_gap=1.0)
    assert len(eu) == 5
    T_b_c = _T_b_c()
    T_w_b = np.eye(4)
    T_w_b[:3, :3] = Rotation.from_rotvec([0, 0, np.pi / 8]).as_matrix()
    T_w_b[:3, 3] = [1.0, 0.0, 0.0]
    np.testing.assert_allclose(eu.poses[1], np.linalg.inv(T_b_c) @ T_w_b @ T_b_c, atol=1e-12)


def test_radtan_distortion_is_undone(tmp_path):
    made = write_euroc(tmp_path / "s", dist=(-0.28, 0.07, 0.0002, 0.00002))
    eu = EurocSequence(tmp_path / "s")
    assert eu.meta["undistorted"] and not np.array_equal(eu.image(0), made["greys"][1])


def test_errors_name_the_file(tmp_path):
    root = tmp_path / "s"
    made = write_euroc(root)
    cam = root / "mav0/cam0"
    (cam / "sensor.yaml").write_text(euroc_sensor_yaml(made["seq"].K, _T_b_c(), SIZE, camera_model="omni"))
    with pytest.raises(DataFormatError, match="only pinhole cameras with radial-tangential"):
        EurocSequence(root)
    (cam / "sensor.yaml").write_text("intrinsics: [1, 2]\n")
    with pytest.raises(DataFormatError, match=r"sensor.yaml: 'intrinsics' must be 4 numbers \[fu, fv, cu, cv\]"):
        EurocSequence(root)
    (cam / "sensor.yaml").write_text(euroc_sensor_yaml(made["seq"].K, _T_b_c(), SIZE))
    (cam / "data.csv").write_text("#timestamp [ns],filename\n1.5e18,a.png\n")
    with pytest.raises(DataFormatError, match=r"data.csv:2: timestamp '1.5e18' is not an integer"):
        EurocSequence(root)
    (cam / "data.csv").write_text("#timestamp [ns],filename\n99999999999999999999,a.png\n")
    with pytest.raises(DataFormatError, match=r"data.csv:2: timestamp '99999999999999999999' is not a nanosecond time"):
        EurocSequence(root)
    (cam / "data.csv").write_text("#timestamp [ns],filename\n2,a.png\n\n2,b.png\n")
    with pytest.raises(DataFormatError, match=r"data.csv:4: camera image timestamp 2 repeats line 2's \(2\); timestamps must increase: sort"):
        EurocSequence(root)
    (cam / "data.csv").write_text("#timestamp [ns],filename\n1,a.png\n2,b.png\n")
    with pytest.raises(DataFormatError, match="0 camera frame.* within the ground truth's time span"):
        EurocSequence(root)
    with pytest.raises(DataFormatError, match="no mav0/cam0/data.csv"):
        EurocSequence(tmp_path)


@pytest.mark.parametrize("defect", ["scaled", "sheared", "reflected", "last row"])
def test_a_non_rigid_T_BS_is_refused_naming_sensor_yaml(tmp_path, defect):
    """A T_BS that is not rigid (a scaled one halved the ground truth's scale, silently) is refused
    with the file and the measured deviation; one printed with 7 digits is accepted."""
    root = tmp_path / "s"
    made = write_euroc(root)
    T = _T_b_c()
    if defect == "scaled":
        T[:3, :3] *= 0.5
    elif defect == "sheared":
        T[0, 1] += 0.01
    elif defect == "reflected":
        T[:3, 0] *= -1
    else:
        T[3] = [0.0, 0.0, 0.1, 1.0]
    cam = root / "mav0/cam0"
    (cam / "sensor.yaml").write_text(euroc_sensor_yaml(made["seq"].K, T, SIZE))
    with pytest.raises(DataFormatError, match=r"sensor.yaml: T_BS has .*it must be a rigid camera-to-body transform"):
        EurocSequence(root)
    (cam / "sensor.yaml").write_text(euroc_sensor_yaml(made["seq"].K, np.round(_T_b_c(), 7), SIZE))
    assert len(EurocSequence(root)) == N - 1


def test_docvo_run_on_a_euroc_directory(tmp_path, capsys):
    """EuRoC has no depth: `--depth gt` is refused in one line; a depth directory runs end to end and the
    TUM output carries the camera's timestamps."""
    made = write_euroc(tmp_path / "s")
    depth_dir = tmp_path / "depth"
    depth_dir.mkdir()
    for i in range(1, N):
        np.save(depth_dir / f"{i:06d}.npy", made["seq"].depth(i))
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "s"), "--method", "doc", "--depth", "gt", "--no-progress", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "depth" in err[0]
    assert main(["run", str(tmp_path / "s"), "--method", "doc", "--depth", f"dir:{depth_dir}", "--lengths", "0.5",
                 "--error-map-frames", "0", "--no-progress", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"EuRoC s cam0: {N - 1} of {N} images inside the ground truth's span")
    t_est, _ = read_tum(out / "trajectory_doc.tum.txt")
    np.testing.assert_allclose(t_est, made["t"][1:] * 1e-9, rtol=0, atol=1e-9)


def test_load_euroc_warns_that_it_goes_and_returns_the_sequence(tmp_path):
    """The old spelling still opens the directory, with a DeprecationWarning naming its replacement and
    the version it goes in."""
    write_euroc(tmp_path / "s")
    with pytest.warns(DeprecationWarning, match=r"removed in docvo 0\.2\.0; use EurocSequence"):
        eu = load_euroc(tmp_path / "s", max_gap=1.0)
    assert isinstance(eu, EurocSequence) and len(eu) == len(EurocSequence(tmp_path / "s", 1.0))
