"""docvo.data.kitti: the real KITTI odometry layout (camera-0 poses moved to camera 2 and re-based),
comment lines in poses, and errors that name the file (rendered sequences: tests/sim/test_sim_writer.py)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from docvo.data.kitti import KittiSequence, is_kitti, read_calib
from docvo.errors import DataFormatError


def test_reads_real_kitti_odometry_layout(kitti_odometry):
    """KITTI: K and baseline from P2/P3, poses from poses/XX.txt moved to camera 2 and
    re-based, no ground truth beyond that."""
    seq = KittiSequence(kitti_odometry())
    assert len(seq) == 3 and seq.size == (20, 10) and not seq.rendered
    assert np.isclose(seq.baseline, 0.54) and np.isclose(seq.K[0, 0], 700.0)
    assert np.array_equal(seq.poses[0], np.eye(4)) and np.allclose(seq.poses[2][:3, 3], [0, 0, 2])
    assert seq.image(1).dtype == np.float32 and np.isclose(seq.image(1).max(), 10 / 255)
    assert seq.depth(0) is None and seq.flow(1) is None and seq.occlusion(1) is None
    assert seq.dynamic_mask(0) is None and seq.explainable_mask(0) is None
    assert np.allclose(seq.times, [0.0, 0.1, 0.2]) and seq.meta["source"] == "kitti-odometry"
    assert is_kitti(seq.path)


def test_kitti_without_poses_has_none(kitti_odometry):
    assert KittiSequence(kitti_odometry(with_poses=False)).poses is None


def test_comment_lines_in_poses_are_accepted_as_by_evo(kitti_odometry):
    """A '#' comment line in the poses file is skipped (the one KITTI pose parser, as evo's reader)."""
    seq_dir = kitti_odometry()
    poses_file = seq_dir.parent.parent / "poses" / "07.txt"
    plain = KittiSequence(seq_dir).poses
    poses_file.write_text("# camera 0, KITTI devkit\n" + poses_file.read_text())
    assert np.array_equal(KittiSequence(seq_dir).poses, plain)


def test_poses_beside_the_images_win_over_the_devkit_file(kitti_odometry):
    seq_dir = kitti_odometry()
    (seq_dir / "poses.txt").write_text("".join(f"1 0 0 {float(i)} 0 1 0 0 0 0 1 0\n" for i in range(3)))
    assert np.allclose(KittiSequence(seq_dir).poses[2][:3, 3], [2, 0, 0])


@pytest.mark.parametrize("breakage, message", [
    (lambda s: (s / "calib.txt").unlink(), "calib.txt"),
    (lambda s: (s / "calib.txt").write_text("P2: 1 2 3\n"), "calib.txt:1: P2 needs 12"),
    (lambda s: (s / "calib.txt").write_text("P2: 0 0 600 0 0 700 180 0 0 0 1 0\nP3: 1 0 0 0 0 1 0 0 0 0 1 0\n"),
     "calib.txt: P2 is not a pinhole projection"),
    (lambda s: (s.parent.parent / "poses" / "07.txt").write_text("1 0 0\n"), "07.txt:1"),
    (lambda s: (s.parent.parent / "poses" / "07.txt").write_text("2 0 0 0 0 1 0 0 0 0 1 0\n" * 3), "07.txt:1"),
    (lambda s: (s.parent.parent / "poses" / "07.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n"), "07.txt: 1 poses for the 3 images"),
    (lambda s: (s / "times.txt").write_text("0\n"), "times.txt"),
    (lambda s: (s / "times.txt").write_text("0\nx\n1\n"), "times.txt:2: time 'x' is not a number"),
    (lambda s: (s / "times.txt").write_text("0\n0.1 0.2\n0.3\n"), "times.txt:2: expected one time in seconds a line, got 2"),
    (lambda s: (s / "times.txt").write_text("0\n\nnan\n0.2\n"), "times.txt:3: time 'nan' is not finite"),
    (lambda s: (s / "times.txt").write_text("0.2\n0.1\n0.0\n"), "times.txt:2: frame timestamp 0.1 comes before line 1's (0.2)"),
    (lambda s: (s / "times.txt").write_text("0\n0.1\n0.1\n"), "times.txt:3: frame timestamp 0.1 repeats line 2's (0.1)"),
    (lambda s: [p.unlink() for p in (s / "image_2").glob("*")], "no PNG images"),
    (lambda s: (s / "image_2" / "000000.png").write_bytes(b"not a png"), "000000.png"),
])
def test_malformed_files_are_named(kitti_odometry, breakage, message):
    """Every malformed file is a DataFormatError whose message names it (and the line, where there is one)."""
    seq = kitti_odometry()
    breakage(seq)
    with pytest.raises(DataFormatError, match=re.escape(message)):
        KittiSequence(seq)


def test_missing_frame_named_on_access(kitti_odometry):
    seq_dir = kitti_odometry()
    seq = KittiSequence(seq_dir)
    (seq_dir / "image_3" / "000001.png").unlink()
    with pytest.raises(DataFormatError, match="image_3/000001.png"):
        seq.image_right(1)


def test_missing_directory(tmp_path):
    with pytest.raises(DataFormatError, match="does not exist"):
        KittiSequence(tmp_path / "nope")


@pytest.mark.parametrize("i, first", [(-1, 0), (3, 0), (0, 1), (1.0, 0)])
def test_frame_and_pair_indices_are_checked(kitti_odometry, i, first):
    """Frames are 0..N-1, pairs 1..N-1 (frame i against frame i-1); anything else is an IndexError."""
    seq = KittiSequence(kitti_odometry())
    with pytest.raises(IndexError, match="out of range"):
        (seq.occlusion if first else seq.image)(i)


def test_read_calib_keeps_every_twelve_number_line(kitti_odometry):
    calib = read_calib(kitti_odometry() / "calib.txt")
    assert set(calib) == {"P0", "P1", "P2", "P3", "Tr"} and calib["P2"].shape == (3, 4)


@pytest.mark.parametrize("meta,message", [
    ('{"channels": 5}', "'channels' must be a list of channel names"),
    ('{"channels": [1, 2]}', "'channels' must be a list of channel names"),
    ('{"depth_format": "tiff"}', "'depth_format' must be one of"),
    ('{"fps": -1}', "'fps' must be a positive finite number, got -1"),
    ('{"fps": NaN}', "'fps' must be a positive finite number, got nan"),
    ('{"fps": "fast"}', "'fps' must be a positive finite number"),
    ("[" * 100000 + "]" * 100000, "nested too deeply"),
    ('"just a string"', "expected a JSON object, got str"),
])
def test_a_pathological_meta_json_is_refused_naming_the_field(tmp_path, meta, message):
    """The fields of a render's meta.json that docvo reads are checked on opening (before: a
    RecursionError or a TypeError deep inside, or a NaN frame rate carried into the outputs)."""
    from docvo.synthetic.corridor import corridor_sequence
    from docvo.testing.dataset_layouts import write_kitti_odometry

    root = write_kitti_odometry(corridor_sequence(3, (24, 16), seed=0), tmp_path / "seq", meta={"seed": 0})
    (root / "meta.json").write_text(meta)
    with pytest.raises(DataFormatError, match="meta.json: .*" + re.escape(message)):
        KittiSequence(root)
