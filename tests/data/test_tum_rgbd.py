"""TUM RGB-D sequences load as pipeline sequences: frames associated by timestamp, depth in metres,
poses re-based, Freiburg calibration and undistortion, clear errors, and `docvo run` on them."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from docvo.cli import main
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import write_tum_rgbd as write_layout
from docvo.data.trajectory_files import read_tum
from docvo.data.tum_rgbd import FREIBURG_CALIBRATION, TumRgbdSequence, load_tum_rgbd
from docvo.errors import DataFormatError

N, SIZE = 7, (64, 48)
DROPPED = 3  # this colour frame gets no depth image


def write_tum_rgbd(root: Path, calibration: bool = True) -> dict:
    """The analytic corridor in the TUM RGB-D layout: colour at 30 Hz, depth 4 ms later (none for
    frame DROPPED), ground truth 1 ms after each colour frame in a mocap world, decoys 15 ms later."""
    seq = corridor_sequence(N, SIZE, seed=0)
    world = np.eye(4)
    world[:3, 3] = [1.0, -2.0, 0.5]  # mocap world: not the first camera
    made = write_layout(seq, root, without_depth=(DROPPED,), world_from_first=world, calibration=calibration)
    return {**made, "seq": seq, "t": made["times"], "keep": made["kept"]}


def test_frames_depth_poses_and_times(tmp_path):
    made = write_tum_rgbd(tmp_path / "seq")
    tum = TumRgbdSequence(tmp_path / "seq")
    keep = made["keep"]
    assert len(tum) == N - 1 and tum.size == SIZE
    np.testing.assert_array_equal(tum.times, made["t"][keep])
    np.testing.assert_allclose(tum.K, made["seq"].K)
    want = np.linalg.inv(made["seq"].poses[keep[0]]) @ made["seq"].poses[keep]
    np.testing.assert_allclose(tum.poses, want, atol=1e-9)  # the decoys 14 ms away are never taken
    for j, i in enumerate(keep):
        np.testing.assert_array_equal(tum.image(j), made["images"][i])
        np.testing.assert_array_equal(tum.depth(j), made["depths"][i])
    assert tum.explainable_mask(0) is None and tum.meta["source"] == "tum-rgbd" and not tum.meta["undistorted"]
    with pytest.raises(IndexError, match="out of range"):
        tum.image(N - 1)


def test_freiburg1_calibration_and_undistortion(tmp_path):
    """Named freiburg1 without calibration.txt: the published K and distortion; images undistorted as
    cv2.undistort does; depth remapped without blending (every value is one of the raw ones)."""
    root = tmp_path / "rgbd_dataset_freiburg1_test"
    made = write_tum_rgbd(root, calibration=False)
    tum = TumRgbdSequence(root)
    (fx, fy, cx, cy), dist = FREIBURG_CALIBRATION["freiburg1"]
    np.testing.assert_allclose(tum.K, [[fx, 0, cx], [0, fy, cy], [0, 0, 1]])
    assert tum.meta["calibration"] == "freiburg1" and tum.meta["undistorted"]
    raw = made["images"][0]
    want = cv2.undistort(raw, tum.K, np.asarray(dist))
    got = tum.image(0)
    assert not np.array_equal(got, raw)
    inner = (slice(8, -8), slice(8, -8))
    # cv2.undistort samples through fixed-point maps (1/32 pixel), the loader through float maps.
    err = np.abs(got[inner] - want[inner])
    assert err.mean() < 1e-3 and err.max() < 0.015, (err.mean(), err.max())
    # Independently of OpenCV: the pixel (u, v) of the undistorted image samples the raw image where the
    # radial-tangential model sends its normalised ray.
    k1, k2, p1, p2, k3 = dist
    v, u = np.mgrid[0:SIZE[1], 0:SIZE[0]].astype(np.float64)
    x, y = (u - cx) / fx, (v - cy) / fy
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    map_u, map_v = tum._undistort.maps
    np.testing.assert_allclose(map_u, fx * xd + cx, atol=1e-3)
    np.testing.assert_allclose(map_v, fy * yd + cy, atol=1e-3)
    assert set(np.unique(tum.depth(0))) <= set(np.unique(made["depths"][0])) | {0.0}


def test_errors_name_the_file(tmp_path):
    root = tmp_path / "plain"
    write_tum_rgbd(root, calibration=False)
    with pytest.raises(DataFormatError, match="names no Freiburg camera"):
        TumRgbdSequence(root)
    (root / "calibration.txt").write_text("500 500 32\n")
    with pytest.raises(DataFormatError, match="calibration.txt: expected 'fx fy cx cy"):
        TumRgbdSequence(root)
    (root / "calibration.txt").write_text("500 500 32 24\n")
    (root / "rgb.txt").write_text("# ok\n1.0 rgb/a.png extra\n")
    with pytest.raises(DataFormatError, match=r"rgb.txt:2: expected 'timestamp filename'"):
        TumRgbdSequence(root)
    (root / "rgb.txt").write_text("# ok\n1.0 rgb/a.png\ninf rgb/b.png\n")
    with pytest.raises(DataFormatError, match=r"rgb.txt:3: timestamp 'inf' is not finite"):
        TumRgbdSequence(root)
    (root / "rgb.txt").write_text("999.0 rgb/a.png\n999.1 rgb/b.png\n")
    depth_list = (root / "depth.txt").read_text()
    (root / "depth.txt").write_text("999.1 depth/b.png\n# comment\n999.0 depth/a.png\n")
    with pytest.raises(DataFormatError, match=r"depth.txt:3: file list timestamp 999.0 comes before line 1's \(999.1\)"):
        TumRgbdSequence(root)
    (root / "depth.txt").write_text(depth_list)
    with pytest.raises(DataFormatError, match="0 colour image.* within 0.02 s; need at least 2"):
        TumRgbdSequence(root)
    with pytest.raises(DataFormatError, match="no rgb.txt"):
        TumRgbdSequence(tmp_path)


def test_docvo_run_on_a_tum_directory_writes_real_timestamps(tmp_path, capsys):
    made = write_tum_rgbd(tmp_path / "seq")
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "seq"), "--method", "none", "doc", "--depth", "gt", "--init", "gt-noisy",
                 "--lengths", "0.5", "--error-map-frames", "0", "--no-progress", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"TUM RGB-D seq: {N - 1} of {N} colour images have a depth image and a pose within 0.02 s")
    t_est, _ = read_tum(out / "trajectory_doc.tum.txt")
    np.testing.assert_array_equal(t_est, made["t"][made["keep"]])
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["sequence"]["source"] == "tum-rgbd" and metrics["sequence"]["frames"] == N - 1
    # Its TUM estimate evaluates against the dataset's own groundtruth.txt, decoys and all, by timestamp.
    assert main(["eval", str(tmp_path / "seq" / "groundtruth.txt"), str(out / "trajectory_doc.tum.txt"),
                 "--lengths", "0.5"]) == 0
    assert f"associated {N - 1} of at most {N - 1} poses" in capsys.readouterr().out


def test_load_tum_rgbd_warns_that_it_goes_and_returns_the_sequence(tmp_path):
    """The old spelling still opens the directory, with a DeprecationWarning naming its replacement and
    the version it goes in."""
    write_tum_rgbd(tmp_path / "seq")
    with pytest.warns(DeprecationWarning, match=r"removed in docvo 0\.2\.0; use TumRgbdSequence"):
        tum = load_tum_rgbd(tmp_path / "seq", max_diff=0.01)
    assert isinstance(tum, TumRgbdSequence) and len(tum) == len(TumRgbdSequence(tmp_path / "seq", 0.01))
