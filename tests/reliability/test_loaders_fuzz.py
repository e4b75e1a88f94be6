"""Loaders under malformed files: random bytes, truncations and byte flips of real files (hypothesis).

Property, for every loader (trajectory files, KITTI-layout sequence directories opened with
``docvo.data.layouts.open_sequence`` and their calib / poses / times / meta / image / depth / mask /
flow files, depth directories, network checkpoints, perturbation tables): reading either succeeds
and gives valid data (finite rigid poses, finite images and depth of the stored size, positive focal
lengths), or raises ``ValueError`` (``docvo.errors.DataFormatError`` and its subclasses for the data
files, ``DepthSourceError``, ...) with the offending file's name in the message.  No other exception
type, and nothing invalid returned silently.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from docvo.data.layouts import open_sequence
from docvo.data.trajectory_files import read_kitti, read_trajectory_stamped, read_tum, write_kitti, write_tum
from docvo.errors import DataFormatError
from docvo.geometry.rigidity import find_invalid_pose
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import write_kitti_odometry
from docvo.vo.depth_sources import DirectoryDepth

#: examples per fuzzed file; DOCVO_FUZZ_SCALE=10 for a deeper run (the suite's default keeps it fast)
SCALE = int(os.environ.get("DOCVO_FUZZ_SCALE", "1"))
FRAMES, SIZE = 3, (24, 16)  # the tiny on-disk sequence


@pytest.fixture(scope="module")
def sequence_dir(tmp_path_factory) -> Path:
    """A 3-frame 24x16 stereo sequence in the rendered KITTI layout (sim.writer; the analytic corridor,
    no GL), every file present."""
    return write_kitti_odometry(corridor_sequence(FRAMES, SIZE, seed=0), tmp_path_factory.mktemp("fuzz") / "seq",
                                meta={"seed": 0, "frames": FRAMES, "size": list(SIZE)})


@pytest.fixture(scope="module")
def trajectory_files(tmp_path_factory) -> dict[str, bytes]:
    """The bytes of a real KITTI and a real TUM file (5 poses of the corridor)."""
    tmp = tmp_path_factory.mktemp("traj")
    poses = corridor_sequence(5, SIZE).poses
    write_kitti(tmp / "k.txt", poses)
    write_tum(tmp / "t.txt", np.arange(5) / 10.0, poses)
    return {"kitti": (tmp / "k.txt").read_bytes(), "tum": (tmp / "t.txt").read_bytes()}


def mutations(data: bytes) -> st.SearchStrategy[bytes]:
    """Random bytes, truncations of ``data``, single-byte flips and a random line dropped or doubled."""
    n = len(data)
    truncated = st.integers(0, max(n - 1, 0)).map(lambda k: data[:k])
    flipped = st.tuples(st.integers(0, n - 1), st.integers(0, 255)).map(lambda p: data[: p[0]] + bytes([p[1]]) + data[p[0] + 1:])
    lines = data.split(b"\n")
    dropped = st.integers(0, len(lines) - 1).map(lambda k: b"\n".join(lines[:k] + lines[k + 1:]))
    doubled = st.integers(0, len(lines) - 1).map(lambda k: b"\n".join(lines[: k + 1] + lines[k:]))
    text_noise = st.text(alphabet=" 0123456789.e-+naif#\t\n\r,", max_size=300).map(str.encode)
    return st.one_of(st.binary(max_size=600), truncated, flipped, dropped, doubled, text_noise)


def assert_named_error(exc: BaseException, name: str, kind: type[Exception] = ValueError) -> None:
    """``exc`` is a ``kind`` (a ValueError; DataFormatError for docvo.data's readers) naming ``name``."""
    assert isinstance(exc, kind), f"{type(exc).__name__}: {exc}"
    assert name in str(exc), str(exc)


def check_poses_valid(P: np.ndarray) -> None:
    assert P.ndim == 3 and P.shape[1:] == (4, 4) and len(P) >= 1
    assert find_invalid_pose(P) is None


FUZZ = settings(max_examples=40 * SCALE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@pytest.mark.parametrize("fmt", ["kitti", "tum"])
@FUZZ
@given(data=st.data())
def test_trajectory_readers_accept_or_name_the_file(fmt, trajectory_files, data) -> None:
    """read_kitti / read_tum / read_trajectory_stamped on mutated files: valid poses or an error naming the file."""
    blob = data.draw(mutations(trajectory_files[fmt]))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"fuzzed.{fmt}.txt"
        path.write_bytes(blob)
        for reader in (read_kitti, lambda p: read_tum(p)[1], lambda p: read_trajectory_stamped(p)[1]):
            try:
                P = reader(path)
            except Exception as e:  # noqa: BLE001 - the property is about the exception type
                assert_named_error(e, "fuzzed", DataFormatError)
            else:
                check_poses_valid(P)


SEQUENCE_FILES = ["calib.txt", "poses.txt", "times.txt", "meta.json", "image_2/000001.png", "image_3/000001.png",
                  "depth/000001.npy", "explainable/000002.png", "dynamic/000000.png", "occlusion/000001.png",
                  "flow/000002.npy"]


def read_everything(path: Path) -> None:
    """Open the sequence and read every member of every frame, checking what comes back."""
    seq = open_sequence(path)
    W, H = seq.size
    assert (W, H) == SIZE and len(seq) == FRAMES
    K = seq.K
    assert np.isfinite(K).all() and K[0, 0] > 0 and K[1, 1] > 0
    if seq.poses is not None:
        check_poses_valid(seq.poses)
    assert isinstance(seq.meta, dict)
    for i in range(len(seq)):
        img = seq.image(i)
        assert img.shape == (H, W, 3) and np.isfinite(img).all()
        right = seq.image_right(i)
        assert right is None or right.shape == (H, W, 3)
        d = seq.depth(i)
        assert d is None or (d.shape == (H, W) and np.isfinite(d).all() and (d >= 0).all())
        for m in (seq.dynamic_mask(i), seq.explainable_mask(i)):
            assert m is None or (m.shape == (H, W) and m.dtype == bool)
        if i >= 1:
            seq.occlusion(i)
            seq.flow(i)


@pytest.mark.parametrize("member", SEQUENCE_FILES)
@settings(max_examples=12 * SCALE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_sequence_loader_accepts_or_names_the_file(member, sequence_dir, data) -> None:
    """One file of a real sequence mutated: open_sequence + reading every frame gives valid data or a
    DataFormatError (a ValueError) naming that file."""
    original = (sequence_dir / member).read_bytes()
    blob = data.draw(mutations(original))
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "seq"
        shutil.copytree(sequence_dir, copy)
        (copy / member).write_bytes(blob)
        try:
            read_everything(copy)
        except Exception as e:  # noqa: BLE001
            assert_named_error(e, Path(member).name, DataFormatError)


@pytest.mark.parametrize("member", ["calib.txt", "poses.txt", "image_2", "depth/000001.npy", "meta.json", "image_2/000002.png"])
def test_sequence_with_a_missing_file_names_it(member, sequence_dir, tmp_path) -> None:
    """A sequence directory missing one file (or the image folder): an error naming it, on open or on read."""
    copy = tmp_path / "seq"
    shutil.copytree(sequence_dir, copy)
    target = copy / member
    shutil.rmtree(target) if target.is_dir() else target.unlink()
    if member == "meta.json":  # documented: without meta.json the directory is read as real KITTI data
        seq = open_sequence(copy)
        assert seq.meta["source"] == "kitti-odometry" and seq.depth(0) is None
        return
    if member == "image_2/000002.png":  # documented: frames are the PNGs present (2 left, poses say 3)
        with pytest.raises(DataFormatError, match="poses.txt: 3 poses for the 2 images"):
            open_sequence(copy)
        return
    with pytest.raises(DataFormatError, match=Path(member).name):
        read_everything(copy)


@FUZZ
@given(data=st.data())
def test_depth_directory_accepts_or_names_the_file(sequence_dir, data) -> None:
    """DirectoryDepth on a mutated .npy depth map: a finite (H, W) map >= 0 or an error naming the file."""
    original = (sequence_dir / "depth" / "000001.npy").read_bytes()
    blob = data.draw(mutations(original))
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "000000.npy").write_bytes(blob)
        try:
            d = DirectoryDepth(tmp).depth(0)
        except Exception as e:  # noqa: BLE001
            assert_named_error(e, "000000.npy")
        else:
            assert d.ndim == 2 and np.isfinite(d).all() and (d >= 0).all()


@FUZZ
@given(data=st.data())
def test_depth_png_directory_accepts_or_names_the_file(sequence_dir, data) -> None:
    """DirectoryDepth on a mutated 16-bit PNG: a map or an error naming the file."""
    import cv2

    with tempfile.TemporaryDirectory() as tmp:
        png = Path(tmp) / "000000.png"
        cv2.imwrite(str(png), (np.load(sequence_dir / "depth" / "000001.npy") * 1000).astype(np.uint16))
        png.write_bytes(data.draw(mutations(png.read_bytes())))
        try:
            d = DirectoryDepth(tmp).depth(0)
        except Exception as e:  # noqa: BLE001
            assert_named_error(e, "000000.png")
        else:
            assert d.ndim == 2 and np.isfinite(d).all() and (d >= 0).all()


@pytest.fixture(scope="module")
def checkpoint_bytes(tmp_path_factory) -> bytes:
    """A real (tiny) networks checkpoint written by docvo.networks."""
    from docvo.networks import checkpoint as ck

    tmp = tmp_path_factory.mktemp("ckpt")
    path = tmp / "networks.pt"
    torch.save({"format": ck.FORMAT, "weights": {"w": torch.zeros(3)}}, path)
    return path.read_bytes()


@settings(max_examples=25 * SCALE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_checkpoint_loader_names_a_bad_file(checkpoint_bytes, data) -> None:
    """load_checkpoint on random bytes or a truncated checkpoint: a dict or a ValueError naming the file."""
    from docvo.networks.checkpoint import load_checkpoint

    blob = data.draw(st.one_of(st.binary(max_size=400), st.integers(0, len(checkpoint_bytes) - 1).map(lambda k: checkpoint_bytes[:k])))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzzed.pt"
        path.write_bytes(blob)
        try:
            load_checkpoint(path)
        except Exception as e:  # noqa: BLE001
            assert_named_error(e, "fuzzed.pt")


@pytest.fixture(scope="module")
def perturbation_bytes(tmp_path_factory) -> bytes:
    """A real perturbation table (docvo.study: 2 magnitudes x 2 trials each of rotation and translation)."""
    from docvo.study.perturbations import make_table

    path = tmp_path_factory.mktemp("pert") / "perturbations.csv"
    make_table(rotation_deg=(1.0, 2.0), translation_m=(0.1,), trials=2, seed=4).save(path)
    return path.read_bytes()


@FUZZ
@given(data=st.data())
def test_perturbation_table_loader_accepts_or_names_the_file(perturbation_bytes, data) -> None:
    """PerturbationTable.load on a mutated perturbations.csv: a table of finite rows or an error naming the file."""
    from docvo.study.perturbations import PerturbationTable

    blob = data.draw(mutations(perturbation_bytes))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzzed.csv"
        path.write_bytes(blob)
        try:
            table = PerturbationTable.load(path)
        except Exception as e:  # noqa: BLE001
            assert_named_error(e, "fuzzed.csv")
        else:
            assert len(table) >= 1 and table.delta.shape == (len(table), 6) and np.isfinite(table.delta).all()
            assert set(table.kind) <= {"rotation", "translation", "combined"}
