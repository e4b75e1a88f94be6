"""Sequences in the KITTI odometry layout: rendered by ``sim`` and real KITTI odometry alike, read lazily.

The layout (``image_2/``, ``image_3/``, ``depth/``, ``dynamic/``, ``explainable/``, ``occlusion/``,
``flow/``, ``calib.txt``, ``poses.txt``, ``times.txt``, ``meta.json``) is the one in
``docs/CONVENTIONS.md`` ("Files"), written by ``sim.writer.SequenceWriter``.

A directory with ``meta.json`` is a rendered one; without it, a real KITTI odometry sequence
(``dataset/sequences/XX`` with image_2, image_3, calib.txt, times.txt; poses from
``dataset/poses/XX.txt`` or a ``poses.txt`` beside the images). Real KITTI poses are those of
camera 0; the reader moves them to camera 2 (the one ``image`` shows) using P2. Poses are read with
the one KITTI pose parser (:func:`docvo.data.trajectory_files.read_kitti`: ``#`` comment lines are
accepted, as evo accepts them) and re-based so the first pose is the identity. Frames are read on
demand; every malformed file raises a :class:`~docvo.errors.DataFormatError` naming it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from docvo.data.frame_files import frame_files
from docvo.data.images import image_file_size, read_depth_png, read_mask, read_rgb
from docvo.data.sequence import check_frame_index
from docvo.data.trajectory_files import check_increasing_stamps, read_kitti
from docvo.errors import DataFormatError
from docvo.geometry.trajectory import rebase_to_first

#: The ground-truth folders of a render that wrote every channel (renders before ``channels``).
_ALL_CHANNELS = ("depth", "dynamic", "explainable", "occlusion", "flow")


def is_kitti(path: str | Path) -> bool:
    """Whether ``path`` looks like a KITTI-layout sequence: has ``image_2/`` (or a rendered ``meta.json``)."""
    return (Path(path) / "image_2").is_dir() or (Path(path) / "meta.json").is_file()


def _read_text(path: Path, what: str) -> str:
    """The UTF-8 text of ``path``; an unreadable or non-text file is a :class:`DataFormatError` naming it."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"{path}: cannot read {what} ({type(exc).__name__}: {exc})") from None


def _check_projection(path: Path, key: str, P: NDArray[np.float64]) -> None:
    """A rectified projection ``P = K [I | t]``: finite, ``K`` upper-triangular with last row
    ``[0, 0, 1]`` and positive focal lengths (else the camera offset and every warp are undefined)."""
    K = P[:, :3]
    if not np.isfinite(P).all():
        raise DataFormatError(f"{path}: {key} has non-finite values")
    if not (K[0, 0] > 0 and K[1, 1] > 0) or abs(K[1, 0]) > 1e-9 or np.abs(K[2] - [0.0, 0.0, 1.0]).max() > 1e-9:
        raise DataFormatError(f"{path}: {key} is not a pinhole projection K [I | t] with fx, fy > 0 and K's last row [0, 0, 1]")


def read_calib(path: Path) -> dict[str, NDArray[np.float64]]:
    """KITTI calib.txt -> {'P0': (3, 4), ...}; every 'KEY: 12 floats' line is kept, P2 and P3 required."""
    if not path.is_file():
        raise DataFormatError(f"missing calibration file {path}")
    out = {}
    for n, line in enumerate(_read_text(path, "calibration").splitlines(), 1):
        if not line.strip():
            continue
        key, sep, rest = line.partition(":")
        try:
            vals = np.array([float(x) for x in rest.split()])
        except ValueError:
            raise DataFormatError(f"{path}:{n}: non-numeric values in line {line[:60]!r}") from None
        if not sep or len(vals) != 12:
            if key.strip() in ("P0", "P1", "P2", "P3"):
                raise DataFormatError(f"{path}:{n}: {key.strip()} needs 12 numbers, got {len(vals)}")
            continue
        out[key.strip()] = vals.reshape(3, 4)
    for k in ("P2", "P3"):
        if k not in out:
            raise DataFormatError(f"{path}: no {k} line (need 'P2: 12 floats' and 'P3: ...')")
        _check_projection(path, k, out[k])
    return out


def read_times(path: Path) -> NDArray[np.float64]:
    """times.txt -> (N,) seconds, one a line (blank lines skipped), finite and strictly increasing:
    the TUM files docvo writes carry them, and ``docvo eval`` pairs those by time."""
    times, lines = [], []
    for n, line in enumerate(_read_text(path, "times").splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) != 1:
            raise DataFormatError(f"{path}:{n}: expected one time in seconds a line, got {len(fields)} fields")
        try:
            t = float(fields[0])
        except ValueError:
            raise DataFormatError(f"{path}:{n}: time {fields[0][:60]!r} is not a number of seconds") from None
        if not np.isfinite(t):
            raise DataFormatError(f"{path}:{n}: time {fields[0]!r} is not finite; give the frame's time in seconds")
        times.append(t)
        lines.append(n)
    check_increasing_stamps(path, times, lines, "frame")
    return np.array(times)


def _names(names: list[str], most: int = 5) -> str:
    """``'a.png', 'b.png' and 3 more``: the first ``most`` of ``names``, quoted."""
    shown = ", ".join(repr(n) for n in names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def check_numbering(folder: Path, frames: list[Path]) -> None:
    """KITTI names frames by number (``000000.png``, ``000001.png``, ...) without gaps: the i-th
    image is the i-th pose.  A file named otherwise among them (a copy, a stray image) or a gap (a
    deleted frame) would pair every later image with another frame's pose, so either is refused
    naming the files; a folder whose names are not numbers at all is taken in frame order."""
    if not any(p.stem.isdigit() for p in frames):
        return
    strays = [p.name for p in frames if not p.stem.isdigit()]
    if strays:
        example = next(p.name for p in frames if p.stem.isdigit())
        raise DataFormatError(f"{folder}: {_names(strays)} {'is' if len(strays) == 1 else 'are'} not named as a frame "
                              f"(a number, as {example}); move {'it' if len(strays) == 1 else 'them'} out of "
                              f"{folder.name}/")
    numbers = [int(p.stem) for p in frames]
    for a, b, n_a, n_b in zip(frames, frames[1:], numbers, numbers[1:]):
        if n_b != n_a + 1:
            width = len(a.stem)
            gap = f"{n_a + 1:0{width}d}.png" + (f"..{n_b - 1:0{width}d}.png" if n_b > n_a + 2 else "")
            raise DataFormatError(f"{folder}: after {a.name} comes {b.name}, frame {gap} is missing (or not a file): "
                                  "frames are numbered without gaps, an image a pose; restore the missing frame or move "
                                  f"the stray images out of {folder.name}/")


def _camera_offset(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """Translation t of a rectified projection P = K [I | t] (camera frame = cam0 frame + t)."""
    return np.linalg.solve(P[:, :3], P[:, 3])


#: ``meta.json`` fields docvo reads, each with what it must be (others are kept as written).
_META_DEPTH_FORMATS = ("npy", "png16")


def read_render_meta(path: Path) -> dict[str, Any]:
    """A render's ``meta.json``: a JSON object whose fields that docvo reads are well-formed
    (``channels`` a list of channel names, ``depth_format`` one of ``npy``/``png16``, ``fps`` a
    positive finite number); a DataFormatError naming the file and the field otherwise."""
    try:
        meta = json.loads(_read_text(path, "metadata"))
    except json.JSONDecodeError as exc:
        raise DataFormatError(f"{path}: not valid JSON ({exc})") from None
    except RecursionError:
        raise DataFormatError(f"{path}: not a render's metadata (JSON nested too deeply to read)") from None
    if not isinstance(meta, dict):
        raise DataFormatError(f"{path}: expected a JSON object, got {type(meta).__name__}")
    channels = meta.get("channels", list(_ALL_CHANNELS))
    if not isinstance(channels, list) or not all(isinstance(c, str) for c in channels):
        raise DataFormatError(f"{path}: 'channels' must be a list of channel names, got {channels!r:.80}")
    if meta.get("depth_format", "npy") not in _META_DEPTH_FORMATS:
        raise DataFormatError(f"{path}: 'depth_format' must be one of {_META_DEPTH_FORMATS}, got {meta['depth_format']!r:.80}")
    fps = meta.get("fps")
    if fps is not None and not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and 0 < fps < float("inf")):
        raise DataFormatError(f"{path}: 'fps' must be a positive finite number, got {fps!r:.80}")
    return meta


class KittiSequence:
    """A rendered or real KITTI-odometry sequence read lazily from a directory: a
    :class:`docvo.data.sequence.GroundTruthSequence` (the ground truth is None for real data)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_dir():
            raise DataFormatError(f"sequence directory {self.path} does not exist")
        meta_path = self.path / "meta.json"
        self.rendered = meta_path.is_file()
        if self.rendered:
            self.meta: dict[str, Any] = read_render_meta(meta_path)
        else:
            self.meta = {"source": "kitti-odometry", "path": str(self.path)}
        left = self.path / "image_2"
        if not left.is_dir():
            raise DataFormatError(f"missing image directory {left}")
        self._frames = frame_files(left, (".png",))
        if not self._frames:
            raise DataFormatError(f"no PNG images in {left}")
        check_numbering(left, self._frames)
        calib = read_calib(self.path / "calib.txt")
        P2, P3 = calib["P2"], calib["P3"]
        self.K = P2[:, :3].copy()
        t2, t3 = _camera_offset(P2), _camera_offset(P3)
        self.baseline = float(t2[0] - t3[0]) if (self.path / "image_3").is_dir() and t2[0] != t3[0] else None
        self.size = image_file_size(self._frames[0])
        self._poses = self._load_poses(t2)
        times_path = self.path / "times.txt"
        self.times = read_times(times_path) if times_path.is_file() else None
        if self.times is not None and len(self.times) != len(self):
            raise DataFormatError(f"{times_path}: {len(self.times)} times for the {len(self)} images {self._frames[0].name}.."
                                  f"{self._frames[-1].name} in {left}: one time a line, a line per image")

    def _load_poses(self, t2: NDArray[np.float64]) -> NDArray[np.float64] | None:
        beside = self.path / "poses.txt"
        devkit = self.path.parent.parent / "poses" / f"{self.path.name}.txt"
        path = beside if beside.is_file() else devkit if devkit.is_file() else None
        if path is None:
            if self.rendered:
                raise DataFormatError(f"missing poses file {beside}")
            return None
        P = read_kitti(path)
        if len(P) != len(self):
            raise DataFormatError(f"{path}: {len(P)} poses for the {len(self)} images {self._frames[0].name}.."
                                  f"{self._frames[-1].name} in {self._frames[0].parent}: one pose a line, a line per image")
        if not self.rendered:            # KITTI ground truth is camera 0: move it to camera 2
            T_c0_c2 = np.eye(4)
            T_c0_c2[:3, 3] = -t2
            P = P @ T_c0_c2
        return rebase_to_first(P)

    def __len__(self) -> int:
        return len(self._frames)

    def _file(self, folder: str, i: int, ext: str) -> Path:
        return self.path / folder / f"{self._frames[i].stem}{ext}"

    def _rgb(self, folder: str, i: int) -> np.ndarray:
        return read_rgb(self._file(folder, i, ".png"), self.size)

    def _ground_truth_file(self, folder: str, i: int, ext: str) -> Path | None:
        """The file of a rendered sequence's ground truth for frame ``i``; None for real data and for
        a channel the render left out (``meta.json``'s ``channels``; older renders wrote them all)."""
        if not self.rendered or folder not in self.meta.get("channels", _ALL_CHANNELS):
            return None
        path = self._file(folder, i, ext)
        if not path.is_file():
            raise DataFormatError(f"missing ground-truth file {path}")
        return path

    def _npy(self, path: Path, shape: tuple[int, ...]) -> np.ndarray:
        try:
            arr = np.load(path, allow_pickle=False)
        except Exception as exc:  # numpy raises ValueError, OSError, EOFError, SyntaxError, TokenError, ... on a bad file
            raise DataFormatError(f"{path}: not a valid .npy file ({exc})") from None
        if arr.shape != shape or arr.dtype != np.float32:
            raise DataFormatError(f"{path}: expected float32 {shape}, got {arr.dtype} {arr.shape}")
        return arr

    def _mask(self, path: Path | None) -> np.ndarray | None:
        return None if path is None else read_mask(path, self.size)

    def image(self, i: int) -> np.ndarray:
        """Left image (camera 2) of frame ``i``: ``(H, W, 3)`` float32 RGB in [0, 1]."""
        return self._rgb("image_2", check_frame_index(i, len(self)))

    def image_right(self, i: int) -> np.ndarray | None:
        """Right image (camera 3) of frame ``i``, as ``image``; None without a stereo baseline."""
        i = check_frame_index(i, len(self))
        return self._rgb("image_3", i) if self.baseline is not None else None

    def depth(self, i: int) -> np.ndarray | None:
        """``(H, W)`` float32 planar depth in metres (0 = no geometry); None for real data and for a
        render without depth.  A ``png16`` render's KITTI-style PNG is read as ``value / 256`` m."""
        png = self.meta.get("depth_format", "npy") == "png16"
        path = self._ground_truth_file("depth", check_frame_index(i, len(self)), ".png" if png else ".npy")
        if path is None:
            return None
        d = read_depth_png(path, 256.0, self.size) if png else self._npy(path, (self.size[1], self.size[0]))
        if not np.isfinite(d).all() or (d < 0).any():
            raise DataFormatError(f"{path}: depth must be finite and >= 0 (0 = no geometry)")
        return d

    @property
    def poses(self) -> NDArray[np.float64] | None:
        """``(N, 4, 4)`` float64 ``T_w_c`` of camera 2, first = identity; None without a poses file."""
        return self._poses

    def dynamic_mask(self, i: int) -> np.ndarray | None:
        return self._mask(self._ground_truth_file("dynamic", check_frame_index(i, len(self)), ".png"))

    def explainable_mask(self, i: int) -> np.ndarray | None:
        return self._mask(self._ground_truth_file("explainable", check_frame_index(i, len(self)), ".png"))

    def occlusion(self, i: int) -> np.ndarray | None:
        return self._mask(self._ground_truth_file("occlusion", check_frame_index(i, len(self), 1), ".png"))

    def flow(self, i: int) -> np.ndarray | None:
        path = self._ground_truth_file("flow", check_frame_index(i, len(self), 1), ".npy")
        return None if path is None else self._npy(path, (self.size[1], self.size[0], 2))
