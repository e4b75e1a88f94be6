"""Writing rendered sequences in the KITTI odometry layout (numpy + OpenCV only; never imports OpenGL).

``SequenceWriter`` (used by ``sim.sequence.render_to_directory``) writes::

    DIR/image_2/000000.png   left RGB        DIR/image_3/000000.png   right RGB (stereo only)
    DIR/depth/000000.npy     float32 (H, W) planar depth in metres, 0 = no geometry (or, with
                             depth_format="png16", 000000.png: uint16 = round(256 * metres), KITTI's,
                             0 also beyond the format's 255.996 m; and depth/units.json, the unit)
    DIR/dynamic/000000.png   0/255 moving-object mask
    DIR/explainable/000000.png  0/255 static Lambertian pixels with geometry
    DIR/occlusion/000001.png 0/255, frames i >= 1, relative to frame i-1
    DIR/flow/000001.npy      float32 (H, W, 2), frames i >= 1, NaN where undefined
    DIR/calib.txt            P0..P3, 12 floats each (P2/P3 rectified left/right, P3[0,3] = -fx b),
                             and Tr (velodyne-to-camera-0; identity: a rendered rig has no lidar)
    DIR/poses.txt            KITTI poses: 12 floats per line, row-major 3x4 T_w_c, first = identity
    DIR/times.txt            seconds, one per line
    DIR/meta.json            seed, every parameter, library versions, GL renderer, the channels
                             written, the depth format (png16: its unit and the pixels beyond range)

Only the ``channels`` asked for are written (all by default; ``rgb`` always): a 200-frame render's
flow alone is half of its bytes.

Every file is written atomically (temporary file in the same directory, fsync, then ``os.replace``)
with the mode a plain ``open`` gives (``0o666`` less the umask), exactly as ``docvo.data.atomic``
writes docvo's outputs; ``meta.json`` is written last, so a directory with it is complete.

The reader is ``docvo.data.kitti.KittiSequence`` (``sim`` never imports ``docvo``); a round-trip test
(``tests/sim/test_sim_writer.py``) pins the two together.
"""

from __future__ import annotations

import io
import json
import os
import platform
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import cv2
import numpy as np

_FRAME = "{:06d}"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` (parents created): a temporary file in the same directory, flushed and
    fsynced, given the usual permissions (``0o666`` less the umask; ``mkstemp`` would leave ``0o600``),
    then renamed onto ``path`` with ``os.replace``.  The same behaviour as
    ``docvo.data.atomic.atomic_file``, which ``sim`` cannot import."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _png(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def _npy(array: np.ndarray) -> bytes:
    b = io.BytesIO()
    np.save(b, array, allow_pickle=False)
    return b.getvalue()


def format_kitti_poses(poses: np.ndarray) -> str:
    """(N, 4, 4) -> KITTI text: 12 floats per line, row-major 3x4, single spaces."""
    # %.18e, as docvo.data.trajectory_files.write_kitti (numpy.savetxt's default, byte-identical to evo):
    # float64 poses survive the round trip exactly (17 significant digits suffice; 19 are written).
    return "".join(" ".join(f"{x:.18e}" for x in T[:3].reshape(-1)) + "\n" for T in poses)


def format_calib(K: np.ndarray, baseline: float | None) -> str:
    """calib.txt for a rectified rig: P0 = P2 = K [I | 0], P1 = P3 = K [I | (-b, 0, 0)], and the
    odometry benchmark's ``Tr`` line (velodyne to camera 0), identity, so that KITTI tools that
    require it (``pykitti.odometry``) open the folder."""
    left = np.hstack([K, np.zeros((3, 1))])
    right = left.copy()
    right[0, 3] = -K[0, 0] * (baseline or 0.0)
    rows = {"P0": left, "P1": right, "P2": left, "P3": right, "Tr": np.eye(4)[:3]}
    # %.12e, unlike the poses (this is not a pose file): the K read back from this text is the K of
    # every result computed on a rendered sequence, so more digits would change those results.
    return "".join(f"{k}: " + " ".join(f"{x:.12e}" for x in P.reshape(-1)) + "\n" for k, P in rows.items())


#: Every channel a render can write (``rgb``, the left and right images, is always written).
CHANNELS: tuple[str, ...] = ("rgb", "depth", "dynamic", "explainable", "occlusion", "flow")
#: ``npy``: float32 metres; ``png16``: KITTI's depth-benchmark PNG, uint16 = round(256 * metres), 0 = none.
DEPTH_FORMATS: tuple[str, ...] = ("npy", "png16")
#: png16's unit: KITTI's depth benchmark stores 256 units a metre.
PNG16_UNITS_PER_METRE = 256.0
#: The largest depth a 16-bit PNG holds (65535 / 256 m); farther geometry is written as 0 (invalid).
PNG16_MAX_M = 65535 / PNG16_UNITS_PER_METRE
#: The sidecar of a png16 ``depth/`` folder, so that a copy of the folder alone still says its unit
#: (read by ``docvo.vo.depth_sources.DirectoryDepth``): ``{"units_per_metre": 256.0, ...}``.
DEPTH_UNITS_FILE = "units.json"


def check_channels(channels: Any) -> tuple[str, ...]:
    """``channels`` as a tuple in ``CHANNELS`` order, ``rgb`` included; a clear error for unknown names."""
    names = tuple(channels)
    unknown = [c for c in names if c not in CHANNELS]
    if unknown:
        raise ValueError(f"unknown channel(s) {', '.join(map(repr, unknown))}; choose from {', '.join(CHANNELS)}")
    return tuple(c for c in CHANNELS if c in names or c == "rgb")


def check_depth_format(depth_format: str) -> str:
    """``depth_format`` if it is one of ``DEPTH_FORMATS``; a clear error otherwise."""
    if depth_format not in DEPTH_FORMATS:
        raise ValueError(f"unknown depth format {depth_format!r}; choose from {', '.join(DEPTH_FORMATS)}")
    return depth_format


def depth_png16(depth: np.ndarray) -> tuple[np.ndarray, int]:
    """float32 metres -> ``(values, beyond)``: KITTI's uint16 depth PNG values (``round(256 d)``)
    and the number of pixels with geometry beyond ``PNG16_MAX_M``, which are written as 0 (invalid):
    a clipped value would be a wrong depth that looks valid."""
    units = np.round(np.maximum(depth.astype(np.float64), 0.0) * PNG16_UNITS_PER_METRE)
    beyond = units > np.iinfo(np.uint16).max
    return np.where(beyond, 0.0, units).astype(np.uint16), int(beyond.sum())


class SequenceWriter:
    """Writes rendered frames (``sim.sequence.FrameRecord``) to a directory, one at a time: the
    ``channels`` asked for (all by default), depth as ``depth_format``.  ``depth_beyond_range``
    counts the png16 pixels written as 0 because they lie beyond ``PNG16_MAX_M`` (``frames_beyond_range``
    the frames that have any)."""

    def __init__(self, out: str | Path, channels: Any = CHANNELS, depth_format: str = "npy") -> None:
        self.channels = check_channels(channels)
        self.depth_format = check_depth_format(depth_format)
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.count = 0
        self.depth_beyond_range = 0
        self.frames_beyond_range = 0

    def write_frame(self, rec: Any) -> None:
        if rec.index != self.count:
            raise ValueError(f"frames must be written in order: expected {self.count}, got {rec.index}")
        name = _FRAME.format(rec.index)
        o, ch = self.out, self.channels
        atomic_write_bytes(o / "image_2" / f"{name}.png", _png(rec.image[..., ::-1]))
        if rec.image_right is not None:
            atomic_write_bytes(o / "image_3" / f"{name}.png", _png(rec.image_right[..., ::-1]))
        if "depth" in ch:
            if self.depth_format == "png16":
                values, beyond = depth_png16(rec.depth)
                atomic_write_bytes(o / "depth" / f"{name}.png", _png(values))
                self.depth_beyond_range += beyond
                self.frames_beyond_range += beyond > 0
            else:
                atomic_write_bytes(o / "depth" / f"{name}.npy", _npy(rec.depth.astype(np.float32)))
        if "dynamic" in ch:
            atomic_write_bytes(o / "dynamic" / f"{name}.png", _png(rec.dynamic.astype(np.uint8) * 255))
        if "explainable" in ch:
            atomic_write_bytes(o / "explainable" / f"{name}.png", _png(rec.explainable.astype(np.uint8) * 255))
        if rec.occlusion is not None:
            if "occlusion" in ch:
                atomic_write_bytes(o / "occlusion" / f"{name}.png", _png(rec.occlusion.astype(np.uint8) * 255))
            if "flow" in ch:
                atomic_write_bytes(o / "flow" / f"{name}.npy", _npy(rec.flow.astype(np.float32)))
        self.count += 1

    def finish(self, K: np.ndarray, baseline: float | None, poses: np.ndarray, times: np.ndarray,
               meta: dict[str, Any]) -> None:
        """Write calibration, poses (re-based, first = identity), times, then meta.json."""
        if len(poses) != self.count or len(times) != self.count:
            raise ValueError(f"{self.count} frames written but {len(poses)} poses / {len(times)} times")
        atomic_write_bytes(self.out / "calib.txt", format_calib(K, baseline).encode())
        atomic_write_bytes(self.out / "poses.txt", format_kitti_poses(poses).encode())
        atomic_write_bytes(self.out / "times.txt", "".join(f"{t:.6e}\n" for t in times).encode())
        meta = {**meta, "channels": list(self.channels), "depth_format": self.depth_format}
        if self.depth_format == "png16" and "depth" in self.channels:
            units = {"depth_format": "png16", "units_per_metre": PNG16_UNITS_PER_METRE, "max_m": PNG16_MAX_M, "invalid": 0}
            atomic_write_bytes(self.out / "depth" / DEPTH_UNITS_FILE, json.dumps(units, indent=1).encode())
            meta |= {"depth_units_per_metre": PNG16_UNITS_PER_METRE,
                     "depth_beyond_range": {"pixels": self.depth_beyond_range, "frames": self.frames_beyond_range,
                                            "max_m": PNG16_MAX_M}}
        atomic_write_bytes(self.out / "meta.json", json.dumps(meta, indent=1, default=str).encode())


def library_versions() -> dict[str, str]:
    """Versions of Python and the libraries that shape a render (no imports of GL)."""
    out = {"python": platform.python_version(), "platform": platform.platform()}
    for dist in ("numpy", "opencv-python-headless", "pyrender2", "PyOpenGL", "trimesh", "tqdm"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out
