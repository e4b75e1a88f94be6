"""On-disk format: round trip of rendered sequences, real KITTI odometry layout, clear errors,
and that sim.io never needs OpenGL."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from sim.io import SequenceFormatError, atomic_write_bytes, load_sequence
from sim.scenes import build_scene, list_scenes


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, gl_context):
    from sim.sequence import generate_sequence, render_to_directory

    kw = dict(scene_params={"n_moving": 1, "texture_size": 64}, progress=False)
    out = render_to_directory("boxes", 3, "64x24", 4, tmp_path_factory.mktemp("seq") / "boxes", **kw)
    return out, generate_sequence("boxes", 3, "64x24", 4, **kw)


@pytest.mark.gl
def test_round_trip_matches_in_memory_sequence(rendered):
    """Everything written and read back equals the in-memory sequence of the same seed."""
    path, mem = rendered
    disk = load_sequence(path)
    assert len(disk) == len(mem) == 3 and disk.size == mem.size == (64, 24)
    assert np.allclose(disk.K, mem.K, atol=1e-9) and abs(disk.baseline - 0.54) < 1e-9
    assert np.allclose(disk.poses, mem.poses, atol=1e-9) and np.array_equal(disk.poses[0], np.eye(4))
    for i in range(3):
        assert np.array_equal(disk.image(i), mem.image(i))
        assert np.array_equal(disk.image_right(i), mem.image_right(i))
        assert np.array_equal(disk.depth(i), mem.depth(i)) and disk.depth(i).dtype == np.float32
        assert np.array_equal(disk.dynamic_mask(i), mem.dynamic_mask(i))
        assert np.array_equal(disk.explainable_mask(i), mem.explainable_mask(i))
    for i in range(1, 3):
        assert np.array_equal(disk.occlusion(i), mem.occlusion(i))
        assert np.array_equal(disk.flow(i), mem.flow(i), equal_nan=True)
    with pytest.raises(IndexError):
        disk.occlusion(0)
    meta = json.loads((path / "meta.json").read_text())
    assert meta["seed"] == 4 and meta["scene_params"]["n_moving"] == 1
    assert meta["gl"]["renderer"] and meta["versions"]["numpy"]
    calib = (path / "calib.txt").read_text().splitlines()
    P3 = np.array(calib[3].split()[1:], float).reshape(3, 4)
    assert np.isclose(P3[0, 3], -mem.K[0, 0] * 0.54)
    poses = np.loadtxt(path / "poses.txt")
    assert poses.shape == (3, 12) and np.allclose(poses[0], np.eye(4)[:3].ravel())
    assert not list(path.rglob("*.tmp")), "no temporary files left behind"


def _fake_kitti(root: Path, n: int = 3, with_poses: bool = True) -> Path:
    seq = root / "sequences" / "07"
    for cam in ("image_2", "image_3"):
        (seq / cam).mkdir(parents=True)
        for i in range(n):
            cv2.imwrite(str(seq / cam / f"{i:06d}.png"), np.full((10, 20, 3), 10 * i, np.uint8))
    fx, b = 700.0, 0.54
    P = lambda tx: f"{fx} 0 600 {tx} 0 {fx} 180 0 0 0 1 0"
    (seq / "calib.txt").write_text(f"P0: {P(0)}\nP1: {P(-fx * 0.54)}\nP2: {P(fx * 0.06)}\n"
                                   f"P3: {P(-fx * (b - 0.06))}\nTr: 1 0 0 0 0 1 0 0 0 0 1 0\n")
    (seq / "times.txt").write_text("".join(f"{0.1 * i}\n" for i in range(n)))
    if with_poses:
        (root / "poses").mkdir()
        lines = [f"1 0 0 0 0 1 0 0 0 0 1 {float(i)}" for i in range(n)]
        (root / "poses" / "07.txt").write_text("\n".join(lines) + "\n")
    return seq


def test_reads_real_kitti_odometry_layout(tmp_path):
    """KITTI: K and baseline from P2/P3, poses from poses/XX.txt moved to camera 2 and
    re-based, no ground truth beyond that."""
    seq = load_sequence(_fake_kitti(tmp_path))
    assert len(seq) == 3 and seq.size == (20, 10)
    assert np.isclose(seq.baseline, 0.54) and np.isclose(seq.K[0, 0], 700.0)
    assert np.array_equal(seq.poses[0], np.eye(4)) and np.allclose(seq.poses[2][:3, 3], [0, 0, 2])
    assert seq.image(1).dtype == np.float32 and np.isclose(seq.image(1).max(), 10 / 255)
    assert seq.depth(0) is None and seq.flow(1) is None and seq.occlusion(1) is None


def test_kitti_without_poses_has_none(tmp_path):
    assert load_sequence(_fake_kitti(tmp_path, with_poses=False)).poses is None


@pytest.mark.parametrize("breakage, message", [
    (lambda s: (s / "calib.txt").unlink(), "calib.txt"),
    (lambda s: (s / "calib.txt").write_text("P2: 1 2 3\n"), "calib.txt:1: P2 needs 12"),
    (lambda s: (s.parent.parent / "poses" / "07.txt").write_text("1 0 0\n"), "07.txt:1"),
    (lambda s: (s / "times.txt").write_text("0\n"), "times.txt"),
    (lambda s: [p.unlink() for p in (s / "image_2").glob("*")], "no PNG images"),
])
def test_malformed_files_are_named(tmp_path, breakage, message):
    seq = _fake_kitti(tmp_path)
    breakage(seq)
    with pytest.raises(SequenceFormatError, match=message.replace(".", r"\.")):
        load_sequence(seq)


def test_missing_frame_named_on_access(tmp_path):
    seq_dir = _fake_kitti(tmp_path)
    seq = load_sequence(seq_dir)
    (seq_dir / "image_3" / "000001.png").unlink()
    with pytest.raises(SequenceFormatError, match="image_3/000001.png"):
        seq.image_right(1)


def test_missing_directory(tmp_path):
    with pytest.raises(SequenceFormatError, match="does not exist"):
        load_sequence(tmp_path / "nope")


def test_atomic_write_replaces_whole_file(tmp_path):
    target = tmp_path / "a" / "f.txt"
    atomic_write_bytes(target, b"one")
    atomic_write_bytes(target, b"two")
    assert target.read_bytes() == b"two" and list(target.parent.iterdir()) == [target]


def test_sim_io_does_not_import_opengl():
    code = "import sim.io, sim.scenes, sys; assert 'OpenGL' not in sys.modules and 'pyrender' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_unknown_scene_lists_the_names():
    with pytest.raises(ValueError) as info:
        build_scene("castle")
    for name in list_scenes():
        assert name in str(info.value)
    with pytest.raises(ValueError, match="has no parameter"):
        build_scene("boxes", n_boxs=3)
