"""Reading the image files of real datasets, with errors that name the file."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

from docvo.errors import DataFormatError


class ImageFileError(DataFormatError):
    """An image file is missing, unreadable, of the wrong size or of the wrong kind."""


def decoder_complaint(e: Exception) -> str:
    """What an OpenCV error says, without its source location and error code: for a ``cv2.error``
    ``"...loadsave.cpp:80: error: (-215:Assertion failed) pixels <= ... in function '...'"``, the
    part after the code."""
    text = str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__
    return re.sub(r"^\(-?\d+:[^)]*\)\s*", "", text.split(" error: ", 1)[-1])


def _read(path: Path, flags: int, size: tuple[int, int] | None) -> np.ndarray:
    if not path.is_file():
        raise ImageFileError(f"missing image {path}")
    # bytes read by Python, decoded by OpenCV: cv2.imread takes the path as UTF-8 text and crashed
    # (segfault) on a name the OS accepts but that is not UTF-8
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as e:
        raise ImageFileError(f"cannot read image {path}: {e.strerror or e}") from None
    try:
        img = cv2.imdecode(data, flags) if data.size else None
    except cv2.error as e:  # e.g. a header claiming more than OpenCV's pixel limit (CV_IO_MAX_IMAGE_PIXELS)
        raise ImageFileError(f"unreadable image {path}: {decoder_complaint(e)}") from None
    if img is None:
        raise ImageFileError(f"unreadable image {path}")
    if size is not None and (img.shape[1], img.shape[0]) != tuple(size):
        raise ImageFileError(f"{path}: size {img.shape[1]}x{img.shape[0]}, expected {size[0]}x{size[1]}")
    return img


def image_file_size(path: Path) -> tuple[int, int]:
    """``(W, H)`` of an image file."""
    img = _read(path, cv2.IMREAD_UNCHANGED, None)
    return img.shape[1], img.shape[0]


def read_rgb(path: Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """``(H, W, 3)`` float32 RGB in [0, 1] of a colour or grey 8-bit image (grey is repeated into
    three channels), optionally checked to be ``size = (W, H)``."""
    bgr = _read(path, cv2.IMREAD_COLOR, size)
    return np.ascontiguousarray(bgr[..., ::-1]).astype(np.float32) / np.float32(255)


def read_mask(path: Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """``(H, W)`` bool of an 8-bit 0/255 mask image (``> 127``), optionally checked to be ``size = (W, H)``."""
    return _read(path, cv2.IMREAD_GRAYSCALE, size) > 127


def read_depth_png(path: Path, units_per_metre: float, size: tuple[int, int] | None = None) -> np.ndarray:
    """``(H, W)`` float32 metres of a 16-bit one-channel depth PNG (0 = no data)."""
    raw = _read(path, cv2.IMREAD_UNCHANGED, size)
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise ImageFileError(f"{path}: expected a 16-bit one-channel depth PNG, got {raw.dtype} with shape {raw.shape}")
    return raw.astype(np.float32) / np.float32(units_per_metre)
