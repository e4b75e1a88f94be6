"""Frame files are read in frame-number order (a folder of 0.png ... 11.png is not read 0, 1, 10,
11, 2, ...), and two names for one frame are refused."""

import cv2
import numpy as np
import pytest

from docvo.data.frame_files import frame_files
from docvo.data.kitti import KittiSequence
from docvo.errors import DataFormatError
from docvo.vo.depth_sources import DirectoryDepth


def _png(path, value):
    cv2.imwrite(str(path), np.full((4, 6, 3), value, np.uint8))


def test_unpadded_names_are_read_by_number(tmp_path):
    for i in range(12):
        _png(tmp_path / f"{i}.png", 10 * i)
    names = [p.name for p in frame_files(tmp_path, (".png",))]
    assert names == [f"{i}.png" for i in range(12)]
    assert [p.name for p in frame_files(tmp_path, (".PNG",))] == names   # suffixes match in any case


def test_prefixed_and_padded_names(tmp_path):
    for name in ("frame_10.png", "frame_2.png", "frame_1.png"):
        _png(tmp_path / name, 0)
    assert [p.name for p in frame_files(tmp_path, (".png",))] == ["frame_1.png", "frame_2.png", "frame_10.png"]


def test_two_names_for_one_frame_are_refused(tmp_path):
    _png(tmp_path / "1.png", 0)
    _png(tmp_path / "01.png", 0)
    with pytest.raises(DataFormatError, match="01.png and 1.png name the same frame"):
        frame_files(tmp_path, (".png",))


def test_a_kitti_folder_and_a_depth_folder_with_unpadded_names(tmp_path):
    """The images of frame i are the i-th by number: image 10 is frame 10, not frame 2."""
    seq = tmp_path / "seq"
    (seq / "image_2").mkdir(parents=True)
    K = "P0: 100 0 3 0 0 100 2 0 0 0 1 0\n"
    (seq / "calib.txt").write_text(K + K.replace("P0", "P1") + K.replace("P0", "P2") + K.replace("P0", "P3"))
    for i in range(12):
        _png(seq / "image_2" / f"{i}.png", 20 * i)
    s = KittiSequence(seq)
    assert [round(float(s.image(i).mean()) * 255) for i in range(12)] == [20 * i for i in range(12)]
    depth = tmp_path / "depth"
    depth.mkdir()
    for i in range(12):
        np.save(depth / f"{i}.npy", np.full((4, 6), float(i + 1), np.float32))
    d = DirectoryDepth(depth, 12)
    assert [float(d.depth(i)[0, 0]) for i in range(12)] == [float(i + 1) for i in range(12)]


@pytest.mark.parametrize("second,how", [("1.0", "repeats"), ("0.5", "comes before")])
def test_tum_timestamps_must_increase(tmp_path, second, how):
    """A repeated or backward stamp in a TUM trajectory or file list is refused with both lines
    (a repeat gave a second image another frame's pose, or scored one estimate pose twice)."""
    from docvo.data.trajectory_files import read_tum
    from docvo.data.tum_rgbd import read_file_list

    traj = tmp_path / "est.txt"
    traj.write_text(f"# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n{second} 0 0 1 0 0 0 1\n")
    with pytest.raises(DataFormatError, match=rf"est.txt:3: TUM trajectory timestamp {second} {how} line 2's \(1.0\)"):
        read_tum(traj)
    rgb = tmp_path / "rgb.txt"
    rgb.write_text(f"1.0 rgb/1.0.png\n{second} rgb/{second}.png\n")
    with pytest.raises(DataFormatError, match=rf"rgb.txt:2: file list timestamp {second} {how} line 1's"):
        read_file_list(rgb)
