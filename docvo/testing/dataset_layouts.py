"""Write any sequence (rendered or analytic) in the on-disk layouts of real datasets.

For tests and lessons of the loaders (the KITTI-odometry layout ``docvo render`` writes,
:mod:`docvo.data.tum_rgbd`, :mod:`docvo.data.euroc`) on a machine without the downloads or a GPU: the written files follow each dataset's published format, and the
returned dict says what the loader should find (timestamps, the frames kept, the exact poses).
Images are quantised to 8 bits and TUM depth to 1/5000 m, as the real files are.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any, Sequence

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from docvo.data.trajectory_files import write_tum
from docvo.data.tum_rgbd import DEPTH_UNITS_PER_METRE

TUM_T0_S = 1305031102.0  # a Unix time like freiburg1's
EUROC_T0_NS = 1403636579763555584  # MH_01_easy's first camera stamp


def _image8(seq: Any, i: int) -> NDArray[np.uint8]:
    return np.round(np.clip(seq.image(i), 0.0, 1.0) * 255).astype(np.uint8)


def write_kitti_odometry(seq: Any, root: str | Path, baseline: float = 0.5, fps: float = 10.0, meta: dict[str, Any] | None = None) -> Path:
    """``seq`` in the KITTI-odometry layout of ``docvo render`` (:class:`sim.writer.SequenceWriter`),
    every file present: left and right images (the same 8-bit image), depth, an all-static dynamic
    mask, explainable where depth > 0, zero occlusion and flow from frame 1, ``calib.txt`` with
    ``baseline`` (m), ``poses.txt``, ``times.txt`` at ``fps`` from 0 and ``meta.json`` (``meta``, by
    default the frame count and size).  Returns ``root``."""
    from sim.writer import SequenceWriter

    root = Path(root)
    n = len(seq)
    writer = SequenceWriter(root)
    for i in range(n):
        img = _image8(seq, i)
        d = seq.depth(i)
        writer.write_frame(SimpleNamespace(
            index=i, image=img, image_right=img, depth=d, dynamic=np.zeros(d.shape, bool), explainable=d > 0,
            occlusion=None if i == 0 else np.zeros(d.shape, bool),
            flow=None if i == 0 else np.zeros((*d.shape, 2), np.float32)))
    meta = {"frames": n, "size": list(seq.size)} if meta is None else meta
    writer.finish(seq.K, baseline, seq.poses, np.arange(n) / fps, meta)
    return root


def write_tum_rgbd(
    seq: Any,
    root: str | Path,
    fps: float = 30.0,
    depth_lag_s: float = 0.004,
    without_depth: Sequence[int] = (),
    decoy_lag_s: float | None = 0.015,
    world_from_first: NDArray[np.float64] | None = None,
    calibration: bool = True,
) -> dict[str, Any]:
    """``seq`` as a TUM RGB-D sequence in ``root``: ``rgb/``, ``depth/`` (16-bit, 5000 a metre, 0
    beyond the 13.1 m the format holds), ``rgb.txt``, ``depth.txt``, ``groundtruth.txt``.

    Colour frames at ``fps`` from :data:`TUM_T0_S` (stamps to the microsecond, as TUM writes them);
    depth ``depth_lag_s`` later, none for the frames in ``without_depth``; ground truth 1 ms after
    each colour frame in the world ``world_from_first @ seq.poses``, plus, with ``decoy_lag_s``,
    wrong poses (0.3 m off) that much after each frame, which a correct association never takes.
    ``calibration`` writes ``calibration.txt`` with ``seq.K`` (no distortion).

    Returns ``times`` (colour stamps), ``kept`` (frames with depth), ``images`` and ``depths`` (what
    the files hold, float32) of every frame.
    """
    root = Path(root)
    (root / "rgb").mkdir(parents=True, exist_ok=True)
    (root / "depth").mkdir(exist_ok=True)
    n = len(seq)
    t = np.round(TUM_T0_S + np.arange(n) / fps, 6)
    rgb_lines, depth_lines = ["# color images", "# timestamp filename"], ["# depth maps", "# timestamp filename"]
    images, depths = [], []
    for i in range(n):
        img8 = _image8(seq, i)
        cv2.imwrite(str(root / f"rgb/{t[i]:.6f}.png"), img8[..., ::-1])
        rgb_lines.append(f"{t[i]:.6f} rgb/{t[i]:.6f}.png")
        d = seq.depth(i)
        d16 = np.where((d > 0) & (d < 65535 / DEPTH_UNITS_PER_METRE), np.round(d * DEPTH_UNITS_PER_METRE), 0).astype(np.uint16)
        images.append(img8.astype(np.float32) / 255)
        depths.append(d16.astype(np.float32) / np.float32(DEPTH_UNITS_PER_METRE))
        if i not in without_depth:
            td = t[i] + depth_lag_s
            cv2.imwrite(str(root / f"depth/{td:.6f}.png"), d16)
            depth_lines.append(f"{td:.6f} depth/{td:.6f}.png")
    (root / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (root / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    world = np.eye(4) if world_from_first is None else np.asarray(world_from_first, dtype=np.float64)
    gt = world @ np.asarray(seq.poses, dtype=np.float64)
    stamps, poses = t + 0.001, gt
    if decoy_lag_s is not None:
        decoys = gt.copy()
        decoys[:, :3, 3] += 0.3
        stamps, poses = np.concatenate([stamps, t + decoy_lag_s]), np.concatenate([gt, decoys])
    order = np.argsort(stamps, kind="stable")
    write_tum(root / "groundtruth.txt", stamps[order], poses[order])
    if calibration:
        K = seq.K
        (root / "calibration.txt").write_text(f"{float(K[0, 0])!r} {float(K[1, 1])!r} {float(K[0, 2])!r} {float(K[1, 2])!r}\n")
    kept = [i for i in range(n) if i not in without_depth]
    return {"times": t, "kept": kept, "images": images, "depths": depths}


def euroc_groundtruth_line(t_ns: int, T_w_b: NDArray[np.float64]) -> str:
    """One line of ``state_groundtruth_estimate0/data.csv``: stamp, position, quaternion (w, x, y, z),
    then velocity and biases (zeros here)."""
    qx, qy, qz, qw = Rotation.from_matrix(T_w_b[:3, :3]).as_quat()
    values = [*T_w_b[:3, 3], qw, qx, qy, qz] + [0.0] * 9
    return f"{int(t_ns)}," + ",".join(f"{float(v):.17g}" for v in values)


def euroc_sensor_yaml(K: NDArray[np.float64], T_b_c: NDArray[np.float64], size: tuple[int, int],
                      distortion: Sequence[float] = (0.0, 0.0, 0.0, 0.0), rate_hz: float = 20.0,
                      camera_model: str = "pinhole") -> str:
    """A ``cam0/sensor.yaml`` as EuRoC writes it."""
    return (
        "sensor_type: camera\ncomment: VI-Sensor cam0 (MT9M034)\n"
        f"T_BS:\n  cols: 4\n  rows: 4\n  data: [{', '.join(repr(float(v)) for v in np.ravel(T_b_c))}]\n"
        f"rate_hz: {rate_hz:g}\nresolution: [{size[0]}, {size[1]}]\ncamera_model: {camera_model}\n"
        f"intrinsics: [{float(K[0, 0])!r}, {float(K[1, 1])!r}, {float(K[0, 2])!r}, {float(K[1, 2])!r}]\n"
        f"distortion_model: radial-tangential\ndistortion_coefficients: [{', '.join(repr(float(d)) for d in distortion)}]\n"
    )


def write_euroc(
    seq: Any,
    root: str | Path,
    T_b_c: NDArray[np.float64] | None = None,
    distortion: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    rate_hz: float = 20.0,
    first_with_groundtruth: int = 1,
    world_from_first: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """``seq`` as a EuRoC MAV sequence in ``root/mav0``: grey ``cam0`` images at ``rate_hz`` from
    :data:`EUROC_T0_NS`, ``sensor.yaml`` with ``seq.K``, ``distortion`` and the body-to-camera
    ``T_b_c`` (identity by default), and body ground truth ``world_from_first @ seq.poses @ inv(T_b_c)``
    sampled at the frame times from frame ``first_with_groundtruth`` on (real recordings start the
    motion capture late).

    Returns ``times_ns`` of every frame and ``greys`` (the images as the loader returns them:
    float32, grey in three channels).
    """
    mav0 = Path(root) / "mav0"
    cam = mav0 / "cam0"
    (cam / "data").mkdir(parents=True, exist_ok=True)
    n = len(seq)
    t = EUROC_T0_NS + np.int64(round(1e9 / rate_hz)) * np.arange(n, dtype=np.int64)
    greys, lines = [], ["#timestamp [ns],filename"]
    for i in range(n):
        grey = cv2.cvtColor(_image8(seq, i), cv2.COLOR_RGB2GRAY)
        cv2.imwrite(str(cam / "data" / f"{t[i]}.png"), grey)
        lines.append(f"{t[i]},{t[i]}.png")
        greys.append(np.repeat(grey[..., None], 3, axis=2).astype(np.float32) / np.float32(255))
    (cam / "data.csv").write_text("\n".join(lines) + "\n")
    T_b_c = np.eye(4) if T_b_c is None else np.asarray(T_b_c, dtype=np.float64)
    (cam / "sensor.yaml").write_text(euroc_sensor_yaml(seq.K, T_b_c, tuple(seq.size), distortion, rate_hz))
    world = np.eye(4) if world_from_first is None else np.asarray(world_from_first, dtype=np.float64)
    T_w_b = world @ np.asarray(seq.poses, dtype=np.float64) @ np.linalg.inv(T_b_c)
    gt = mav0 / "state_groundtruth_estimate0"
    gt.mkdir(parents=True, exist_ok=True)
    rows = ["#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
            "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
            "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]"]
    rows += [euroc_groundtruth_line(int(t[i]), T_w_b[i]) for i in range(first_with_groundtruth, n)]
    (gt / "data.csv").write_text("\n".join(rows) + "\n")
    return {"times_ns": t, "greys": greys}
