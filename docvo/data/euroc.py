"""Real EuRoC MAV sequences (Burri et al., IJRR 2016; ASL layout) as a pipeline ``Sequence``.

Layout, as unpacked (``MH_01_easy/``; the directory given may be the sequence or its ``mav0/``)::

    mav0/cam0/data.csv        "#timestamp [ns],filename" lines; images in mav0/cam0/data/ (8-bit grey)
    mav0/cam0/sensor.yaml     T_BS (camera to body, 4x4 row-major), intrinsics [fu, fv, cu, cv],
                              distortion_model radial-tangential, distortion_coefficients [k1, k2, p1, p2]
    mav0/state_groundtruth_estimate0/data.csv
                              timestamp [ns], p_RS_R (3), q_RS (w, x, y, z), ...: body (IMU) pose in
                              the world, 200 Hz

Frames are the left camera's (cam0) images inside the ground truth's time span; each frame's pose is
the ground truth interpolated at its timestamp (positions linearly, rotations by slerp), moved from
the body to the camera with ``T_w_c = T_w_b T_BS``, then re-based so that the first is the identity.
A frame farther than ``max_gap`` seconds from the nearest ground-truth sample (a gap in the motion
capture) is dropped.  Images are grey, repeated into three channels, and undistorted to the same
``K``.  EuRoC has no depth: ``depth(i)`` is None, so use network depth or a depth directory.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from docvo.data.images import image_file_size, read_rgb
from docvo.data.sequence import check_frame_index
from docvo.data.trajectory_files import check_increasing_stamps
from docvo.data.undistortion import Undistorter
from docvo.errors import DataFormatError
from docvo.geometry.rigidity import find_invalid_pose
from docvo.geometry.trajectory import rebase_to_first
from docvo.metrics.association import nearest_within

MAX_GAP_S = 0.02  # ground truth runs at 200 Hz: 4 samples missing


def _mav0(path: Path) -> Path:
    return path if path.name == "mav0" else path / "mav0"


def is_euroc(path: str | Path) -> bool:
    """Whether ``path`` (a sequence or its ``mav0/``) looks like a EuRoC MAV sequence."""
    return (_mav0(Path(path)) / "cam0" / "data.csv").is_file()


def _csv_rows(path: Path, min_columns: int) -> list[tuple[int, list[str]]]:
    if not path.is_file():
        raise DataFormatError(f"missing {path}")
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise DataFormatError(f"{path}: cannot read ({e})") from None
    rows = []
    for number, line in enumerate(lines, start=1):
        if line.startswith("#") or not line.strip():
            continue
        fields = [f.strip() for f in line.split(",")]
        if len(fields) < min_columns:
            raise DataFormatError(f"{path}:{number}: expected at least {min_columns} comma-separated fields, got {len(fields)}")
        rows.append((number, fields))
    if not rows:
        raise DataFormatError(f"{path}: has no data lines")
    return rows


def _nanoseconds(path: Path, number: int, text: str) -> int:
    try:
        ns = int(text)
    except ValueError:
        raise DataFormatError(f"{path}:{number}: timestamp {text!r} is not an integer number of nanoseconds") from None
    if not 0 <= ns < 2**63:  # the int64 stamps every reader of them holds
        raise DataFormatError(f"{path}:{number}: timestamp {text[:40]!r} is not a nanosecond time in 0..2^63-1")
    return ns


def _increasing_nanoseconds(path: Path, rows: list[tuple[int, list[str]]], what: str) -> NDArray[np.int64]:
    """The first column of ``rows`` as integer nanoseconds, strictly increasing (compared as exact
    integers): frames pair with the ground truth by time, and the TUM files docvo writes carry them."""
    stamps = [_nanoseconds(path, n, f[0]) for n, f in rows]
    check_increasing_stamps(path, stamps, [n for n, _ in rows], what)
    return np.array(stamps, dtype=np.int64)


def read_camera_list(path: Path) -> tuple[NDArray[np.int64], list[str]]:
    """Timestamps (ns, strictly increasing) and file names of ``cam0/data.csv``."""
    rows = _csv_rows(path, 2)
    return _increasing_nanoseconds(path, rows, "camera image"), [f[1] for _, f in rows]


def read_groundtruth(path: Path) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Timestamps (ns, strictly increasing) and body poses ``T_w_b (N, 4, 4)`` of
    ``state_groundtruth_estimate0/data.csv``."""
    rows = _csv_rows(path, 8)
    stamps = _increasing_nanoseconds(path, rows, "ground-truth")
    try:
        values = np.array([[float(v) for v in f[1:8]] for _, f in rows])
    except ValueError as e:
        raise DataFormatError(f"{path}: not a number in a position or quaternion column ({e})") from None
    if not np.isfinite(values).all():
        raise DataFormatError(f"{path}: non-finite position or quaternion")
    norms = np.linalg.norm(values[:, 3:7], axis=1)
    if np.any(norms < 1e-9):
        raise DataFormatError(f"{path}:{rows[int(np.argmin(norms))][0]}: zero quaternion")
    T = np.tile(np.eye(4), (len(rows), 1, 1))
    T[:, :3, :3] = Rotation.from_quat(values[:, [4, 5, 6, 3]]).as_matrix()  # file order w, x, y, z
    T[:, :3, 3] = values[:, :3]
    return stamps, T


def _numbers(path: Path, doc: dict[str, Any], key: str, count: int, what: str, default: Any = None,
             name: str | None = None) -> list[float]:
    """The list ``doc[key]`` of ``count`` finite numbers (``what`` says which), or a DataFormatError
    naming the file, the entry (``name``, by default ``key``) and what it must be."""
    value = doc.get(key, default) if default is not None else doc.get(key)
    key = name or key
    if value is None:
        raise DataFormatError(f"{path}: no '{key}' entry (expected {what})")
    try:
        numbers = [float(v) for v in value]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != count or not np.isfinite(numbers).all():
        raise DataFormatError(f"{path}: '{key}' must be {what}, got {value!r:.80}")
    return numbers


def read_camera_yaml(path: Path) -> dict[str, Any]:
    """``K``, ``distortion`` (4,), ``T_b_c`` (4, 4), ``size`` and ``rate_hz`` of a ``sensor.yaml``;
    a DataFormatError naming the file and the entry for anything else."""
    if not path.is_file():
        raise DataFormatError(f"missing {path}")
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise DataFormatError(f"{path}: not a EuRoC camera sensor.yaml ({type(e).__name__}: {' '.join(str(e).split())})") from None
    if not isinstance(doc, dict):
        raise DataFormatError(f"{path}: not a EuRoC camera sensor.yaml (expected a mapping of entries such as "
                              f"'intrinsics: [fu, fv, cu, cv]', got a {type(doc).__name__})")
    model = doc.get("camera_model", "pinhole")
    dist_model = doc.get("distortion_model", "radial-tangential")
    if model != "pinhole" or dist_model not in ("radial-tangential", "radtan"):
        raise DataFormatError(f"{path}: only pinhole cameras with radial-tangential distortion are supported, "
                              f"got {model!r} / {dist_model!r}")
    fu, fv, cu, cv = _numbers(path, doc, "intrinsics", 4, "4 numbers [fu, fv, cu, cv] in pixels")
    if not (fu > 0 and fv > 0):
        raise DataFormatError(f"{path}: 'intrinsics' [fu, fv, cu, cv] must have focal lengths fu, fv > 0, got {fu:g}, {fv:g}")
    dist = _numbers(path, doc, "distortion_coefficients", 4, "4 numbers [k1, k2, p1, p2]", default=[0, 0, 0, 0])
    T_BS = doc.get("T_BS")
    T = np.array(_numbers(path, T_BS if isinstance(T_BS, dict) else {}, "data", 16,
                          "16 numbers, the 4x4 camera-to-body transform row by row", name="T_BS: data")).reshape(4, 4)
    size = _numbers(path, doc, "resolution", 2, "2 whole numbers [width, height] > 0")
    if not all(v > 0 and v == int(v) for v in size):
        raise DataFormatError(f"{path}: 'resolution' must be 2 whole numbers [width, height] > 0, got {doc['resolution']!r:.80}")
    rate = doc.get("rate_hz", 0.0)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0 <= rate < float("inf"):
        raise DataFormatError(f"{path}: 'rate_hz' must be a frame rate in Hz >= 0, got {rate!r:.80}")
    invalid = find_invalid_pose(T[None])
    if invalid is not None:  # a scaled T_BS would rescale the whole ground truth
        raise DataFormatError(f"{path}: T_BS {invalid[1]}; it must be a rigid camera-to-body transform")
    K = np.array([[fu, 0.0, cu], [0.0, fv, cv], [0.0, 0.0, 1.0]])
    return {"K": K, "distortion": np.array(dist), "T_b_c": T, "size": (int(size[0]), int(size[1])), "rate_hz": float(rate)}


class EurocSequence:
    """The left camera of a EuRoC MAV sequence, read lazily (see the module docstring)."""

    def __init__(self, path: str | Path, max_gap: float = MAX_GAP_S) -> None:
        self.path = Path(path)
        mav0 = _mav0(self.path)
        if not is_euroc(self.path):
            raise DataFormatError(f"{self.path}: not a EuRoC MAV sequence (no mav0/cam0/data.csv)")
        cam = read_camera_yaml(mav0 / "cam0" / "sensor.yaml")
        t_cam, names = read_camera_list(mav0 / "cam0" / "data.csv")
        gt_path = mav0 / "state_groundtruth_estimate0" / "data.csv"
        t_gt, T_w_b = read_groundtruth(gt_path)
        # Seconds from the first ground-truth sample: small numbers, resolved far below a nanosecond
        # (absolute 1.4e9 s stamps would resolve only about 0.2 microseconds).
        s_cam, s_gt = (t_cam - t_gt[0]) * 1e-9, (t_gt - t_gt[0]) * 1e-9
        inside = (s_cam >= s_gt[0]) & (s_cam <= s_gt[-1])
        near, _ = nearest_within(s_cam, s_gt, max_gap)
        keep = np.intersect1d(np.flatnonzero(inside), near)
        if keep.size < 2:
            raise DataFormatError(
                f"{gt_path}: {keep.size} camera frame(s) lie within the ground truth's time span with a sample "
                f"within {max_gap:g} s; need at least 2")
        slerp = Slerp(s_gt, Rotation.from_matrix(T_w_b[:, :3, :3]))
        T = np.tile(np.eye(4), (keep.size, 1, 1))
        T[:, :3, :3] = slerp(s_cam[keep]).as_matrix()
        T[:, :3, 3] = np.stack([np.interp(s_cam[keep], s_gt, T_w_b[:, k, 3]) for k in range(3)], axis=1)
        self._poses = rebase_to_first(T @ cam["T_b_c"])
        self.times = t_cam[keep] * 1e-9
        self._files = [mav0 / "cam0" / "data" / names[i] for i in keep.tolist()]
        self.K = cam["K"]
        self.size = image_file_size(self._files[0])
        if self.size != cam["size"]:
            raise DataFormatError(f"{self._files[0]}: size {self.size[0]}x{self.size[1]}, sensor.yaml says "
                                  f"{cam['size'][0]}x{cam['size'][1]}")
        self._undistort = Undistorter(self.K, cam["distortion"], self.size)
        self.baseline: float | None = None  # cam0 alone is read: no stereo partner (training reads this)
        self.meta: dict[str, Any] = {
            "source": "euroc", "path": str(self.path), "camera": "cam0", "frames": len(self._files),
            "camera_images": int(t_cam.size), "undistorted": self._undistort.active,
        }
        if cam["rate_hz"] > 0:
            self.meta["fps"] = cam["rate_hz"]
        self.meta["summary"] = (
            f"EuRoC {self.path.resolve().parent.name if self.path.name == 'mav0' else self.path.name} cam0: "
            f"{len(self._files)} of {t_cam.size} images inside the ground truth's span; {self.size[0]}x{self.size[1]}"
            + (", undistorted" if self._undistort.active else "") + "; no depth")

    def __len__(self) -> int:
        return len(self._files)

    def image(self, i: int) -> np.ndarray:
        """Frame ``i``: ``(H, W, 3)`` float32 in [0, 1], the grey image in every channel, undistorted."""
        return self._undistort.image(read_rgb(self._files[check_frame_index(i, len(self))], self.size))

    def image_right(self, i: int) -> None:
        """None: this loader reads cam0 only (EuRoC's cam1 is not used)."""
        check_frame_index(i, len(self))
        return None

    def depth(self, i: int) -> None:
        check_frame_index(i, len(self))
        return None

    def explainable_mask(self, i: int) -> None:
        check_frame_index(i, len(self))
        return None

    @property
    def poses(self) -> np.ndarray:
        """``(N, 4, 4)`` float64 ``T_w_c`` of cam0 at the frames' timestamps, first = identity."""
        return self._poses


def load_euroc(path: str | Path, max_gap: float = MAX_GAP_S) -> EurocSequence:
    """Deprecated since docvo 0.1.0, removed in 0.2.0: use :class:`EurocSequence` (what this returns), as
    :func:`docvo.data.layouts.open_sequence` does."""
    warnings.warn("load_euroc() is deprecated and will be removed in docvo 0.2.0; use EurocSequence(path, max_gap), which it returns",
                  DeprecationWarning, stacklevel=2)
    return EurocSequence(path, max_gap)
