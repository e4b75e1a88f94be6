"""Sequences on disk in the KITTI odometry layout (numpy + OpenCV only; never imports OpenGL).

Rendered sequences (``SequenceWriter``, ``sim.sequence.render_to_directory``)::

    DIR/image_2/000000.png   left RGB        DIR/image_3/000000.png   right RGB (stereo only)
    DIR/depth/000000.npy     float32 (H, W) planar depth in metres, 0 = no geometry
    DIR/dynamic/000000.png   0/255 moving-object mask
    DIR/explainable/000000.png  0/255 static Lambertian pixels with geometry
    DIR/occlusion/000001.png 0/255, frames i >= 1, relative to frame i-1
    DIR/flow/000001.npy      float32 (H, W, 2), frames i >= 1, NaN where undefined
    DIR/calib.txt            P0..P3, 12 floats each (P2/P3 rectified left/right, P3[0,3] = -fx b)
    DIR/poses.txt            KITTI poses: 12 floats per line, row-major 3x4 T_w_c, first = identity
    DIR/times.txt            seconds, one per line
    DIR/meta.json            seed, every parameter, library versions, GL renderer

Every file is written atomically (temporary file in the same directory, then ``os.replace``);
``meta.json`` is written last, so a directory with it is complete.

``load_sequence`` reads such directories and real KITTI odometry sequences
(``dataset/sequences/XX`` with image_2, image_3, calib.txt, times.txt; poses from
``dataset/poses/XX.txt`` or a ``poses.txt`` beside the images). Real KITTI poses are those of
camera 0; the loader moves them to camera 2 (the one ``image`` shows) using P2 and re-bases them
so the first pose is the identity. Frames are read on demand.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from sim.dataset import Sequence

_FRAME = "{:06d}"


class SequenceFormatError(ValueError):
    """A sequence file is missing or malformed; the message names the file."""


# -- writing ----------------------------------------------------------------------------------
def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same directory and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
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
    import io as _io

    b = _io.BytesIO()
    np.save(b, array, allow_pickle=False)
    return b.getvalue()


def format_kitti_poses(poses: np.ndarray) -> str:
    """(N, 4, 4) -> KITTI text: 12 floats per line, row-major 3x4."""
    return "".join(" ".join(f"{x:.12e}" for x in T[:3].reshape(-1)) + "\n" for T in poses)


def format_calib(K: np.ndarray, baseline: float | None) -> str:
    """calib.txt for a rectified rig: P0 = P2 = K [I | 0], P1 = P3 = K [I | (-b, 0, 0)]."""
    left = np.hstack([K, np.zeros((3, 1))])
    right = left.copy()
    right[0, 3] = -K[0, 0] * (baseline or 0.0)
    rows = {"P0": left, "P1": right, "P2": left, "P3": right}
    return "".join(f"{k}: " + " ".join(f"{x:.12e}" for x in P.reshape(-1)) + "\n" for k, P in rows.items())


class SequenceWriter:
    """Writes rendered frames (``sim.sequence.FrameRecord``) to a directory, one at a time."""

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.count = 0

    def write_frame(self, rec: Any) -> None:
        if rec.index != self.count:
            raise ValueError(f"frames must be written in order: expected {self.count}, got {rec.index}")
        name = _FRAME.format(rec.index)
        o = self.out
        atomic_write_bytes(o / "image_2" / f"{name}.png", _png(rec.image[..., ::-1]))
        if rec.image_right is not None:
            atomic_write_bytes(o / "image_3" / f"{name}.png", _png(rec.image_right[..., ::-1]))
        atomic_write_bytes(o / "depth" / f"{name}.npy", _npy(rec.depth.astype(np.float32)))
        atomic_write_bytes(o / "dynamic" / f"{name}.png", _png(rec.dynamic.astype(np.uint8) * 255))
        atomic_write_bytes(o / "explainable" / f"{name}.png", _png(rec.explainable.astype(np.uint8) * 255))
        if rec.occlusion is not None:
            atomic_write_bytes(o / "occlusion" / f"{name}.png", _png(rec.occlusion.astype(np.uint8) * 255))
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


# -- reading ----------------------------------------------------------------------------------
def _read_text(path: Path, what: str) -> str:
    """The UTF-8 text of ``path``; an unreadable or non-text file is a :class:`SequenceFormatError` naming it."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SequenceFormatError(f"{path}: cannot read {what} ({type(exc).__name__}: {exc})") from None


def _check_projection(path: Path, key: str, P: np.ndarray) -> None:
    """A rectified projection ``P = K [I | t]``: finite, ``K`` upper-triangular with last row
    ``[0, 0, 1]`` and positive focal lengths (else the camera offset and every warp are undefined)."""
    K = P[:, :3]
    if not np.isfinite(P).all():
        raise SequenceFormatError(f"{path}: {key} has non-finite values")
    if not (K[0, 0] > 0 and K[1, 1] > 0) or abs(K[1, 0]) > 1e-9 or np.abs(K[2] - [0.0, 0.0, 1.0]).max() > 1e-9:
        raise SequenceFormatError(f"{path}: {key} is not a pinhole projection K [I | t] with fx, fy > 0 and K's last row [0, 0, 1]")


def read_calib(path: Path) -> dict[str, np.ndarray]:
    """KITTI calib.txt -> {'P0': (3, 4), ...}; every 'KEY: 12 floats' line is kept."""
    if not path.is_file():
        raise SequenceFormatError(f"missing calibration file {path}")
    out = {}
    for n, line in enumerate(_read_text(path, "calibration").splitlines(), 1):
        if not line.strip():
            continue
        key, sep, rest = line.partition(":")
        try:
            vals = np.array([float(x) for x in rest.split()])
        except ValueError:
            raise SequenceFormatError(f"{path}:{n}: non-numeric values in line {line[:60]!r}") from None
        if not sep or len(vals) != 12:
            if key.strip() in ("P0", "P1", "P2", "P3"):
                raise SequenceFormatError(f"{path}:{n}: {key.strip()} needs 12 numbers, got {len(vals)}")
            continue
        out[key.strip()] = vals.reshape(3, 4)
    for k in ("P2", "P3"):
        if k not in out:
            raise SequenceFormatError(f"{path}: no {k} line (need 'P2: 12 floats' and 'P3: ...')")
        _check_projection(path, k, out[k])
    return out


def read_kitti_poses(path: Path) -> np.ndarray:
    """KITTI poses file -> (N, 4, 4) float64; every pose finite and rigid (to 1e-4, as docvo's reader)."""
    rows = []
    for n, line in enumerate(_read_text(path, "poses").splitlines(), 1):
        if not line.strip():
            continue
        try:
            vals = [float(x) for x in line.split()]
        except ValueError:
            raise SequenceFormatError(f"{path}:{n}: non-numeric pose values") from None
        if len(vals) != 12:
            raise SequenceFormatError(f"{path}:{n}: a KITTI pose line has 12 numbers, got {len(vals)}")
        if not np.isfinite(vals).all():
            raise SequenceFormatError(f"{path}:{n}: non-finite pose values")
        R = np.array(vals).reshape(3, 4)[:, :3]
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-4 or abs(np.linalg.det(R) - 1.0) > 1e-4:
            raise SequenceFormatError(f"{path}:{n}: the rotation block is not a rotation (R^T R != I or det R != 1)")
        rows.append((n, vals))
    if not rows:
        raise SequenceFormatError(f"{path}: no poses")
    P = np.tile(np.eye(4), (len(rows), 1, 1))
    P[:, :3] = np.array([vals for _, vals in rows]).reshape(-1, 3, 4)
    return P


def read_times(path: Path) -> np.ndarray:
    """times.txt -> (N,) seconds, finite."""
    try:
        times = np.array([float(x) for x in _read_text(path, "times").split()])
    except ValueError:
        raise SequenceFormatError(f"{path}: times must be one number per line") from None
    if not np.isfinite(times).all():
        raise SequenceFormatError(f"{path}: non-finite times")
    return times


def _camera_offset(P: np.ndarray) -> np.ndarray:
    """Translation t of a rectified projection P = K [I | t] (camera frame = cam0 frame + t)."""
    return np.linalg.solve(P[:, :3], P[:, 3])


class DiskSequence(Sequence):
    """A rendered or real KITTI-odometry sequence read lazily from a directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_dir():
            raise SequenceFormatError(f"sequence directory {self.path} does not exist")
        meta_path = self.path / "meta.json"
        self.rendered = meta_path.is_file()
        if self.rendered:
            try:
                self.meta = json.loads(_read_text(meta_path, "metadata"))
            except json.JSONDecodeError as exc:
                raise SequenceFormatError(f"{meta_path}: not valid JSON ({exc})") from None
            if not isinstance(self.meta, dict):
                raise SequenceFormatError(f"{meta_path}: expected a JSON object, got {type(self.meta).__name__}")
        else:
            self.meta = {"source": "kitti-odometry", "path": str(self.path)}
        left = self.path / "image_2"
        if not left.is_dir():
            raise SequenceFormatError(f"missing image directory {left}")
        self._frames = sorted(left.glob("*.png"))
        if not self._frames:
            raise SequenceFormatError(f"no PNG images in {left}")
        calib = read_calib(self.path / "calib.txt")
        P2, P3 = calib["P2"], calib["P3"]
        self.K = P2[:, :3].copy()
        t2, t3 = _camera_offset(P2), _camera_offset(P3)
        self.baseline = float(t2[0] - t3[0]) if (self.path / "image_3").is_dir() and t2[0] != t3[0] else None
        first = self._read_image(self._frames[0])
        self.size = (first.shape[1], first.shape[0])
        self._poses = self._load_poses(t2)
        times_path = self.path / "times.txt"
        self.times = read_times(times_path) if times_path.is_file() else None
        if self.times is not None and len(self.times) != len(self):
            raise SequenceFormatError(f"{times_path}: {len(self.times)} times for {len(self)} images")

    def _load_poses(self, t2: np.ndarray) -> np.ndarray | None:
        beside = self.path / "poses.txt"
        devkit = self.path.parent.parent / "poses" / f"{self.path.name}.txt"
        path = beside if beside.is_file() else devkit if devkit.is_file() else None
        if path is None:
            if self.rendered:
                raise SequenceFormatError(f"missing poses file {beside}")
            return None
        P = read_kitti_poses(path)
        if len(P) != len(self):
            raise SequenceFormatError(f"{path}: {len(P)} poses for {len(self)} images")
        if not self.rendered:            # KITTI ground truth is camera 0: move it to camera 2
            T_c0_c2 = np.eye(4)
            T_c0_c2[:3, 3] = -t2
            P = P @ T_c0_c2
        out = np.linalg.inv(P[0]) @ P
        out[0] = np.eye(4)
        return out

    def __len__(self) -> int:
        return len(self._frames)

    def _name(self, i: int) -> str:
        return self._frames[i].stem

    def _read_image(self, path: Path) -> np.ndarray:
        if not path.is_file():
            raise SequenceFormatError(f"missing image {path}")
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise SequenceFormatError(f"unreadable image {path}")
        if hasattr(self, "size") and (bgr.shape[1], bgr.shape[0]) != self.size:
            raise SequenceFormatError(f"{path}: size {bgr.shape[1]}x{bgr.shape[0]}, expected {self.size}")
        return np.ascontiguousarray(bgr[..., ::-1])

    def _rgb(self, folder: str, i: int) -> np.ndarray:
        return self._read_image(self.path / folder / f"{self._name(i)}.png").astype(np.float32) / np.float32(255)

    def _optional(self, folder: str, i: int, ext: str) -> Path | None:
        if not self.rendered:
            return None
        path = self.path / folder / f"{self._name(i)}{ext}"
        if not path.is_file():
            raise SequenceFormatError(f"missing ground-truth file {path}")
        return path

    def _npy(self, path: Path, shape: tuple[int, ...]) -> np.ndarray:
        try:
            arr = np.load(path, allow_pickle=False)
        except Exception as exc:  # numpy raises ValueError, OSError, EOFError, SyntaxError, TokenError, ... on a bad file
            raise SequenceFormatError(f"{path}: not a valid .npy file ({exc})") from None
        if arr.shape != shape or arr.dtype != np.float32:
            raise SequenceFormatError(f"{path}: expected float32 {shape}, got {arr.dtype} {arr.shape}")
        return arr

    def _mask(self, path: Path | None) -> np.ndarray | None:
        if path is None:
            return None
        m = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if m is None or (m.shape[1], m.shape[0]) != self.size:
            raise SequenceFormatError(f"{path}: unreadable mask or wrong size")
        return m > 127

    def image(self, i: int) -> np.ndarray:
        return self._rgb("image_2", self._check(i))

    def image_right(self, i: int) -> np.ndarray | None:
        i = self._check(i)
        return self._rgb("image_3", i) if self.baseline is not None else None

    def depth(self, i: int) -> np.ndarray | None:
        path = self._optional("depth", self._check(i), ".npy")
        if path is None:
            return None
        d = self._npy(path, (self.size[1], self.size[0]))
        if not np.isfinite(d).all() or (d < 0).any():
            raise SequenceFormatError(f"{path}: depth must be finite and >= 0 (0 = no geometry)")
        return d

    @property
    def poses(self) -> np.ndarray | None:
        return self._poses

    def dynamic_mask(self, i: int) -> np.ndarray | None:
        return self._mask(self._optional("dynamic", self._check(i), ".png"))

    def explainable_mask(self, i: int) -> np.ndarray | None:
        return self._mask(self._optional("explainable", self._check(i), ".png"))

    def occlusion(self, i: int) -> np.ndarray | None:
        return self._mask(self._optional("occlusion", self._check(i, 1), ".png"))

    def flow(self, i: int) -> np.ndarray | None:
        path = self._optional("flow", self._check(i, 1), ".npy")
        return None if path is None else self._npy(path, (self.size[1], self.size[0], 2))


def load_sequence(path: str | Path) -> DiskSequence:
    """Open a rendered sequence directory or a real KITTI odometry sequence (lazily)."""
    return DiskSequence(path)
