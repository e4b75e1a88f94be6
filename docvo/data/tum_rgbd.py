"""Real TUM RGB-D sequences (Sturm et al., IROS 2012) as a pipeline ``Sequence`` (numpy + OpenCV only).

Layout, as downloaded and unpacked (``rgbd_dataset_freiburg1_xyz/``)::

    rgb.txt            "timestamp filename" lines (rgb/<timestamp>.png, 640x480 8-bit colour), "#" comments
    depth.txt          the same for depth/<timestamp>.png: 16-bit, 5000 units a metre, 0 = no data
    groundtruth.txt    TUM trajectory "timestamp tx ty tz qx qy qz qw" at 100 Hz (motion capture): the
                       pose T_w_c of the colour camera's optical centre, OpenCV axes (z forward)
    calibration.txt    optional (docvo's, not TUM's): "fx fy cx cy [k1 k2 p1 p2 k3]" of the colour camera

Frames are the colour images that have a depth image within ``max_diff`` seconds (when ``depth.txt``
exists) and a ground-truth pose within ``max_diff`` (when ``groundtruth.txt`` exists), each paired
with the nearest one, as TUM's ``associate.py`` pairs them (0.02 s).  Depth is already registered to
the colour image by the Kinect driver, pixel for pixel.

Intrinsics: ``calibration.txt`` if present, else the published calibration of the Freiburg camera
the directory name names (``freiburg1`` / ``freiburg2`` / ``freiburg3``).  Freiburg 1 and 2 images
are distorted (radial-tangential): images are undistorted to the same ``K`` (bilinear) and depth with
nearest-neighbour remapping (depths are never blended), so pixels keep their 1:1 pairing.
Poses are re-based so that the first frame's pose is the identity, as for every docvo sequence.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from docvo.data.images import image_file_size, read_depth_png, read_rgb
from docvo.data.sequence import check_frame_index
from docvo.data.trajectory_files import check_increasing_stamps, read_tum
from docvo.data.undistortion import Undistorter
from docvo.errors import DataFormatError
from docvo.geometry.trajectory import rebase_to_first
from docvo.metrics.association import nearest_within

DEPTH_UNITS_PER_METRE = 5000.0
MAX_DIFF_S = 0.02  # TUM's associate.py default
#: Published colour-camera calibration: fx, fy, cx, cy and OpenCV distortion (k1, k2, p1, p2, k3).
FREIBURG_CALIBRATION: dict[str, tuple[tuple[float, float, float, float], tuple[float, ...]]] = {
    "freiburg1": ((517.3, 516.5, 318.6, 255.3), (0.2624, -0.9531, -0.0054, 0.0026, 1.1633)),
    "freiburg2": ((520.9, 521.0, 325.1, 249.7), (0.2312, -0.7849, -0.0033, -0.0001, 0.9172)),
    "freiburg3": ((535.4, 539.2, 320.1, 247.6), (0.0, 0.0, 0.0, 0.0, 0.0)),
}


def is_tum_rgbd(path: str | Path) -> bool:
    """Whether ``path`` looks like a TUM RGB-D sequence directory (has ``rgb.txt``)."""
    return (Path(path) / "rgb.txt").is_file()


def read_file_list(path: Path) -> tuple[NDArray[np.float64], list[str]]:
    """Timestamps ``(N,)`` and relative file names of a TUM ``rgb.txt`` / ``depth.txt``."""
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise DataFormatError(f"{path}: cannot read ({e})") from None
    stamps, names, numbers = [], [], []
    for number, line in enumerate(lines, start=1):
        if line.startswith("#") or not line.strip():
            continue
        fields = line.split()
        if len(fields) != 2:
            raise DataFormatError(f"{path}:{number}: expected 'timestamp filename', got {len(fields)} fields")
        try:
            t = float(fields[0])
        except ValueError:
            raise DataFormatError(f"{path}:{number}: timestamp {fields[0]!r} is not a number") from None
        if not np.isfinite(t):
            raise DataFormatError(f"{path}:{number}: timestamp {fields[0]!r} is not finite; give the file's time in seconds")
        stamps.append(t)
        names.append(fields[1])
        numbers.append(number)
    if not stamps:
        raise DataFormatError(f"{path}: lists no files")
    check_increasing_stamps(path, stamps, numbers, "file list")
    return np.asarray(stamps), names


def _calibration(path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    """``K``, distortion ``(5,)`` and where they came from."""
    own = path / "calibration.txt"
    if own.is_file():
        try:
            values = [float(v) for v in own.read_text().split()]
        except (OSError, ValueError) as e:
            raise DataFormatError(f"{own}: expected 'fx fy cx cy [k1 k2 p1 p2 k3]' ({e})") from None
        if len(values) not in (4, 9) or not np.isfinite(values).all() or values[0] <= 0 or values[1] <= 0:
            raise DataFormatError(f"{own}: expected 'fx fy cx cy [k1 k2 p1 p2 k3]' with fx, fy > 0, got {values}")
        (fx, fy, cx, cy), dist, source = values[:4], values[4:] or [0.0] * 5, str(own)
    else:
        match = re.search(r"freiburg[123]", path.resolve().name)
        if match is None:
            raise DataFormatError(
                f"{path}: cannot tell the camera: the directory name names no Freiburg camera "
                "(freiburg1/2/3) and there is no calibration.txt ('fx fy cx cy [k1 k2 p1 p2 k3]')")
        (fx, fy, cx, cy), dist = FREIBURG_CALIBRATION[match.group(0)]
        source = match.group(0)
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    return K, np.asarray(dist, dtype=np.float64), source


class TumRgbdSequence:
    """A TUM RGB-D sequence read lazily (see the module docstring for frames, intrinsics and poses)."""

    def __init__(self, path: str | Path, max_diff: float = MAX_DIFF_S) -> None:
        self.path = Path(path)
        if not is_tum_rgbd(self.path):
            raise DataFormatError(f"{self.path}: not a TUM RGB-D sequence (no rgb.txt)")
        t_rgb, rgb_names = read_file_list(self.path / "rgb.txt")
        keep = np.arange(t_rgb.size)
        depth_of = None
        if (self.path / "depth.txt").is_file():
            t_depth, depth_names = read_file_list(self.path / "depth.txt")
            i_rgb, i_depth = nearest_within(t_rgb, t_depth, max_diff)
            depth_of = dict(zip(i_rgb.tolist(), (depth_names[j] for j in i_depth)))
            keep = np.intersect1d(keep, i_rgb)
        poses = None
        gt_path = self.path / "groundtruth.txt"
        if gt_path.is_file():
            t_gt, T_gt = read_tum(gt_path)
            i_rgb, i_gt = nearest_within(t_rgb, t_gt, max_diff)
            gt_of = dict(zip(i_rgb.tolist(), i_gt.tolist()))
            keep = np.intersect1d(keep, i_rgb)
        if keep.size < 2:
            raise DataFormatError(
                f"{self.path}: {keep.size} colour image(s) have a depth image and a ground-truth pose within "
                f"{max_diff:g} s; need at least 2")
        if gt_path.is_file():
            poses = rebase_to_first(T_gt[[gt_of[i] for i in keep.tolist()]])
        self._poses = poses
        self.times = t_rgb[keep]
        self._rgb = [rgb_names[i] for i in keep.tolist()]
        self._depth = None if depth_of is None else [depth_of[i] for i in keep.tolist()]
        self.K, distortion, calibration = _calibration(self.path)
        self.size = image_file_size(self.path / self._rgb[0])
        self._undistort = Undistorter(self.K, distortion, self.size)
        self.baseline: float | None = None  # one camera: no stereo partner (training reads this)
        self.meta: dict[str, Any] = {
            "source": "tum-rgbd", "path": str(self.path), "calibration": calibration,
            "frames": len(self._rgb), "colour_images": int(t_rgb.size), "max_diff_s": max_diff,
            "undistorted": self._undistort.active,
        }
        self.meta["summary"] = (
            f"TUM RGB-D {self.path.name}: {len(self._rgb)} of {t_rgb.size} colour images have a depth image and a pose "
            f"within {max_diff:g} s; {self.size[0]}x{self.size[1]}, calibration {calibration}"
            + (", undistorted" if self._undistort.active else ""))

    def __len__(self) -> int:
        return len(self._rgb)

    def image(self, i: int) -> np.ndarray:
        """Colour image of frame ``i``: ``(H, W, 3)`` float32 RGB in [0, 1], undistorted."""
        return self._undistort.image(read_rgb(self.path / self._rgb[check_frame_index(i, len(self))], self.size))

    def image_right(self, i: int) -> None:
        """None: TUM RGB-D has one colour camera."""
        check_frame_index(i, len(self))
        return None

    def depth(self, i: int) -> np.ndarray | None:
        """Planar depth of frame ``i`` in metres, ``(H, W)`` float32, 0 = no data; None without depth.txt."""
        i = check_frame_index(i, len(self))
        if self._depth is None:
            return None
        return self._undistort.depth(read_depth_png(self.path / self._depth[i], DEPTH_UNITS_PER_METRE, self.size))

    def explainable_mask(self, i: int) -> np.ndarray | None:
        check_frame_index(i, len(self))
        return None

    @property
    def poses(self) -> np.ndarray | None:
        """``(N, 4, 4)`` float64 ``T_w_c`` of the frames, first = identity; None without groundtruth.txt."""
        return self._poses


def load_tum_rgbd(path: str | Path, max_diff: float = MAX_DIFF_S) -> TumRgbdSequence:
    """Deprecated since docvo 0.1.0, removed in 0.2.0: use :class:`TumRgbdSequence` (what this returns), as
    :func:`docvo.data.layouts.open_sequence` does."""
    warnings.warn("load_tum_rgbd() is deprecated and will be removed in docvo 0.2.0; use TumRgbdSequence(path, max_diff), which it returns",
                  DeprecationWarning, stacklevel=2)
    return TumRgbdSequence(path, max_diff)
