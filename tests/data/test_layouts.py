"""docvo.data.layouts: every supported layout is recognised and opened with its reader, and a directory
of no supported layout is a DataFormatError naming it and every marker looked for."""

from __future__ import annotations

import numpy as np
import pytest

from docvo.data.euroc import EurocSequence
from docvo.data.kitti import KittiSequence
from docvo.data.layouts import LAYOUTS, detect_layout, open_sequence
from docvo.data.tum_rgbd import TumRgbdSequence
from docvo.errors import DataFormatError
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import write_euroc, write_tum_rgbd


@pytest.fixture(scope="module")
def corridor():
    return corridor_sequence(4, (32, 16), seed=0)


def test_tum_rgbd_directory_opens_as_tum(tmp_path, corridor):
    write_tum_rgbd(corridor, tmp_path / "seq")
    assert detect_layout(tmp_path / "seq") == "tum-rgbd"
    assert isinstance(open_sequence(str(tmp_path / "seq")), TumRgbdSequence)


@pytest.mark.parametrize("sub", ["", "mav0"])
def test_euroc_directory_or_its_mav0_opens_as_euroc(tmp_path, corridor, sub):
    write_euroc(corridor, tmp_path / "MH")
    assert detect_layout(tmp_path / "MH" / sub) == "euroc"
    assert isinstance(open_sequence(tmp_path / "MH" / sub), EurocSequence)


def test_kitti_odometry_directory_opens_as_kitti(kitti_odometry):
    seq_dir = kitti_odometry()
    assert detect_layout(seq_dir) == "kitti"
    seq = open_sequence(seq_dir)
    assert isinstance(seq, KittiSequence) and np.array_equal(seq.poses, KittiSequence(seq_dir).poses)


def test_rendered_directory_without_images_is_kitti_and_names_the_missing_folder(tmp_path):
    """meta.json marks a rendered directory: it is read as KITTI and the missing image_2/ is named."""
    (tmp_path / "meta.json").write_text("{}")
    assert detect_layout(tmp_path) == "kitti"
    with pytest.raises(DataFormatError, match="missing image directory .*image_2"):
        open_sequence(tmp_path)


def test_unknown_layout_names_the_path_and_every_layout_looked_for(tmp_path):
    (tmp_path / "notes.txt").write_text("not a sequence")
    with pytest.raises(DataFormatError) as info:
        open_sequence(tmp_path)
    message = str(info.value)
    assert message.startswith(f"{tmp_path}: not a sequence directory of a supported layout")
    for marker in ("rgb.txt", "mav0/cam0/data.csv", "image_2/", "meta.json"):
        assert marker in message
    assert len(LAYOUTS) == 3


def test_missing_directory_is_named(tmp_path):
    with pytest.raises(DataFormatError, match="nope: no such sequence directory"):
        detect_layout(tmp_path / "nope")
