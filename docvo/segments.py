"""Default KITTI segment lengths for sequences shorter than KITTI's (numpy only, no torch)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from docvo.metrics import KITTI_SEGMENT_LENGTHS, path_distances

_NICE_STEPS = (1.0, 2.0, 5.0, 10.0, 25.0, 50.0, 100.0)


def default_segment_lengths(gt_w_c: ArrayLike) -> tuple[float, ...]:
    """KITTI's 100, 200, ..., 800 m scaled to the ground-truth path: ``step * (1..8)`` with ``step``
    the largest of 1, 2, 5, 10, 25, 50, 100 m such that ``8 step <= 0.6 * path length`` (1 m if none).

    A 150 m street gets 10, 20, ..., 80 m; a KITTI sequence of 1.4 km or more gets the devkit's lengths.
    """
    length = float(path_distances(np.asarray(gt_w_c, dtype=np.float64))[-1])
    fitting = [s for s in _NICE_STEPS if 8 * s <= 0.6 * length]
    step = fitting[-1] if fitting else _NICE_STEPS[0]
    return KITTI_SEGMENT_LENGTHS if step == 100.0 else tuple(step * k for k in range(1, 9))
