"""sim.writer: what it writes is read back exactly by docvo.data.kitti (the round trip that pins the
writer in sim to the reader in docvo), the same file modes, fsync and pose precision as docvo's
writers, and that sim.writer never needs OpenGL."""

from __future__ import annotations

import json
import os
import stat
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from docvo.data.atomic import write_bytes_atomic
from docvo.data.kitti import KittiSequence
from docvo.data.trajectory_files import write_kitti
from sim.sequence import rebase
from sim.writer import CHANNELS, SequenceWriter, atomic_write_bytes, format_kitti_poses


def random_poses(n: int, seed: int) -> np.ndarray:
    """``(n, 4, 4)`` rigid poses with random rotations and translations of a few metres, first = I."""
    rng = np.random.default_rng(seed)
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=seed).as_matrix()
    T[:, :3, 3] = rng.normal(scale=5.0, size=(n, 3))
    return rebase(T)


def write_records(out: Path, n: int = 3, size: tuple[int, int] = (24, 16), seed: int = 0) -> dict:
    """``n`` random frames (the fields of ``sim.sequence.FrameRecord``) written with SequenceWriter, and
    what was written."""
    rng = np.random.default_rng(seed)
    W, H = size
    recs = [SimpleNamespace(
        index=i, image=rng.integers(0, 256, (H, W, 3), dtype=np.uint8), image_right=rng.integers(0, 256, (H, W, 3), dtype=np.uint8),
        depth=rng.uniform(0.0, 30.0, (H, W)).astype(np.float32) * (rng.random((H, W)) > 0.1),
        dynamic=rng.random((H, W)) > 0.8, explainable=rng.random((H, W)) > 0.3,
        occlusion=None if i == 0 else rng.random((H, W)) > 0.9,
        flow=None if i == 0 else rng.normal(size=(H, W, 2)).astype(np.float32)) for i in range(n)]
    K = np.array([[0.58 * W, 0.0, (W - 1) / 2.0], [0.0, 0.58 * W, (H - 1) / 2.0], [0.0, 0.0, 1.0]])
    poses, times = random_poses(n, seed), np.arange(n) / 10.0
    writer = SequenceWriter(out)
    for rec in recs:
        writer.write_frame(rec)
    writer.finish(K, 0.54, poses, times, {"seed": seed, "frames": n})
    return {"recs": recs, "K": K, "poses": poses, "times": times}


def test_docvo_reads_back_exactly_what_the_writer_wrote(tmp_path):
    """Round trip sim.writer -> docvo.data.kitti, no GL: images, depth, masks, flow and poses bit for
    bit; K and baseline to the calibration's 13 digits; times to the 7 digits of times.txt."""
    made = write_records(tmp_path / "seq")
    seq = KittiSequence(tmp_path / "seq")
    assert seq.rendered and len(seq) == 3 and seq.size == (24, 16)
    assert seq.meta == {"seed": 0, "frames": 3, "channels": list(CHANNELS), "depth_format": "npy"}
    assert np.array_equal(seq.poses, made["poses"]), "poses.txt round-trips float64 exactly"
    assert np.allclose(seq.K, made["K"], rtol=1e-12, atol=0) and abs(seq.baseline - 0.54) < 1e-12
    assert np.allclose(seq.times, made["times"], rtol=1e-6)
    for i, rec in enumerate(made["recs"]):
        assert np.array_equal(seq.image(i), rec.image.astype(np.float32) / np.float32(255))
        assert np.array_equal(seq.image_right(i), rec.image_right.astype(np.float32) / np.float32(255))
        assert np.array_equal(seq.depth(i), rec.depth) and seq.depth(i).dtype == np.float32
        assert np.array_equal(seq.dynamic_mask(i), rec.dynamic)
        assert np.array_equal(seq.explainable_mask(i), rec.explainable)
        if i >= 1:
            assert np.array_equal(seq.occlusion(i), rec.occlusion)
            assert np.array_equal(seq.flow(i), rec.flow)
    assert not list((tmp_path / "seq").rglob("*.tmp")), "no temporary files left behind"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_poses_text_is_byte_identical_to_docvo_trajectory_files(tmp_path, seed):
    """One KITTI pose precision: sim's poses.txt text equals docvo's write_kitti file (evo's format)."""
    poses = random_poses(7, seed)
    write_kitti(tmp_path / "docvo.txt", poses)
    assert format_kitti_poses(poses).encode() == (tmp_path / "docvo.txt").read_bytes()


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_atomic_writes_have_docvo_mode_and_fsync(tmp_path, monkeypatch, umask):
    """sim's atomic_write_bytes and docvo's write_bytes_atomic give a file the same mode (0o666 less the
    umask, not mkstemp's 0o600) and both fsync it before the rename."""
    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd))[1])
    old = os.umask(umask)
    try:
        atomic_write_bytes(tmp_path / "sim.bin", b"x")
        assert len(synced) == 1, "sim's writer fsyncs"
        write_bytes_atomic(tmp_path / "docvo.bin", b"x")
        assert len(synced) == 2, "docvo's writer fsyncs"
    finally:
        os.umask(old)
    modes = [stat.S_IMODE((tmp_path / name).stat().st_mode) for name in ("sim.bin", "docvo.bin")]
    assert modes == [0o666 & ~umask] * 2


def test_atomic_write_replaces_whole_file(tmp_path):
    target = tmp_path / "a" / "f.txt"
    atomic_write_bytes(target, b"one")
    atomic_write_bytes(target, b"two")
    assert target.read_bytes() == b"two" and list(target.parent.iterdir()) == [target]


def test_frames_must_be_written_in_order(tmp_path):
    writer = SequenceWriter(tmp_path)
    with pytest.raises(ValueError, match="expected 0, got 1"):
        writer.write_frame(SimpleNamespace(index=1))


def test_sim_writer_does_not_import_opengl_or_docvo():
    code = ("import sim.writer, sim.scenes, sys; "
            "assert not {'OpenGL', 'pyrender', 'docvo'} & set(sys.modules), sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, gl_context):
    from sim.sequence import generate_sequence, render_to_directory

    kw = dict(scene_params={"n_moving": 1, "texture_size": 64}, progress=False)
    out = render_to_directory("boxes", 3, "64x24", 4, tmp_path_factory.mktemp("seq") / "boxes", **kw)
    return out, generate_sequence("boxes", 3, "64x24", 4, **kw)


@pytest.mark.gl
def test_rendered_directory_matches_in_memory_sequence(rendered):
    """render_to_directory read back by docvo.data.kitti equals generate_sequence of the same seed."""
    path, mem = rendered
    disk = KittiSequence(path)
    assert len(disk) == len(mem) == 3 and disk.size == mem.size == (64, 24)
    assert np.allclose(disk.K, mem.K, atol=1e-9) and abs(disk.baseline - 0.54) < 1e-9
    assert np.array_equal(disk.poses, mem.poses) and np.array_equal(disk.poses[0], np.eye(4))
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
    assert not list(path.rglob("*.tmp")), "no temporary files left behind"
    modes = {stat.S_IMODE(p.stat().st_mode) for p in path.rglob("*") if p.is_file()}
    umask = os.umask(0)
    os.umask(umask)
    assert modes == {0o666 & ~umask}, "every rendered file has the mode docvo's outputs get"


@pytest.mark.gl
def test_pykitti_opens_the_rendered_layout(rendered, tmp_path):
    """The rendered folder, placed as a KITTI odometry sequence (``sequences/00``, ground truth as
    ``poses/00.txt``), opens with ``pykitti.odometry``: its calibration, poses and images are ours."""
    pykitti = pytest.importorskip("pykitti")
    path, mem = rendered
    (tmp_path / "sequences").mkdir()
    (tmp_path / "sequences" / "00").symlink_to(path, target_is_directory=True)
    (tmp_path / "poses").mkdir()
    shutil.copy(path / "poses.txt", tmp_path / "poses" / "00.txt")
    data = pykitti.odometry(str(tmp_path), "00")
    assert np.allclose(data.calib.K_cam2, mem.K, atol=1e-9) and np.allclose(data.calib.T_cam0_velo, np.eye(4))
    assert abs(data.calib.b_rgb - 0.54) < 1e-9
    assert len(data.poses) == 3 and np.allclose(np.array(data.poses), mem.poses, atol=1e-12)
    assert np.array_equal(np.asarray(data.get_cam2(1)), (mem.image(1) * 255).round().astype(np.uint8))


def test_png16_depth_beyond_its_range_is_written_invalid_and_counted(tmp_path):
    """png16 holds at most 65535 / 256 m: a plane 394-406 m away is written as 0 (invalid, never
    clipped to a wrong 255.996 m), every such pixel is counted in meta.json, depth within range is
    kept to 1/512 m, and depth/units.json states the unit, so the folder alone says how to read it
    (issue 37, class 4)."""
    H, W = 16, 24
    far = np.linspace(394.0, 406.0, H * W, dtype=np.float32).reshape(H, W)
    near = np.where(np.arange(W) < 6, np.float32(12.3), np.float32(0.0)) * np.ones((H, 1), np.float32)
    recs = [SimpleNamespace(index=i, image=np.zeros((H, W, 3), np.uint8), image_right=None, depth=d,
                            dynamic=np.zeros((H, W), bool), explainable=np.ones((H, W), bool), occlusion=None, flow=None)
            for i, d in enumerate([far, np.where(near > 0, near, far), near])]
    writer = SequenceWriter(tmp_path, depth_format="png16")
    for rec in recs:
        writer.write_frame(rec)
    writer.finish(np.array([[20.0, 0, 11.5], [0, 20.0, 7.5], [0, 0, 1]]), None, random_poses(3, 0), np.arange(3) / 10.0, {})
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["depth_beyond_range"] == {"pixels": H * W + H * (W - 6), "frames": 2, "max_m": 65535 / 256}
    assert meta["depth_units_per_metre"] == 256.0
    assert json.loads((tmp_path / "depth" / "units.json").read_text())["units_per_metre"] == 256.0
    seq = KittiSequence(tmp_path)
    assert np.array_equal(seq.depth(0), np.zeros((H, W), np.float32))
    assert np.array_equal(seq.depth(1) > 0, near > 0) and np.allclose(seq.depth(1)[near > 0], 12.3, atol=1 / 512)
    assert np.allclose(seq.depth(2), near, atol=1 / 512)
