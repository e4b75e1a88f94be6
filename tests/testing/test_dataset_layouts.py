"""Sequences written in a dataset's layout open with docvo's reader and give back what was written."""

import numpy as np

from docvo.data.layouts import detect_layout, open_sequence
from docvo.geometry.trajectory import rebase_to_first
from docvo.synthetic.corridor import corridor_sequence
from docvo.testing.dataset_layouts import write_kitti_odometry


def test_kitti_odometry_layout_round_trips_through_open_sequence(tmp_path):
    """Images (8-bit), depth, poses (re-based on the first), intrinsics, times and meta of ``write_kitti_odometry`` are what the
    KITTI reader returns."""
    seq = corridor_sequence(3, (24, 16), seed=0)
    root = write_kitti_odometry(seq, tmp_path / "seq", meta={"seed": 0})
    assert detect_layout(root) == "kitti"
    back = open_sequence(root)
    assert len(back) == 3 and tuple(back.size) == (24, 16)
    np.testing.assert_allclose(back.K, seq.K, rtol=1e-12)
    np.testing.assert_allclose(back.poses, rebase_to_first(seq.poses), atol=1e-12)  # the layout stores T_c0_c
    np.testing.assert_allclose(back.times, [0.0, 0.1, 0.2])
    for i in range(3):
        np.testing.assert_array_equal(back.image(i), np.round(seq.image(i) * 255).astype(np.uint8) / np.float32(255))
        np.testing.assert_array_equal(back.depth(i), seq.depth(i))
    assert back.meta["seed"] == 0
