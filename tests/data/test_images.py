"""Contracts of docvo.data.images, the image-file readers of real datasets: RGB in [0, 1] (grey
repeated), masks above 127, 16-bit depth in metres, and every failure an ImageFileError that names
the file (a missing, unreadable, wrongly sized or wrongly typed image; a name that is not UTF-8 is
read). That it is a DataFormatError: tests/data/test_data_format_errors.py."""

import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from docvo.data.images import ImageFileError, decoder_complaint, image_file_size, read_depth_png, read_mask, read_rgb


def _write(path: Path, array: np.ndarray) -> Path:
    assert cv2.imwrite(str(path), array)
    return path


def test_colour_is_rgb_in_0_1_and_grey_is_repeated(tmp_path):
    """A BGR file reads as ``(H, W, 3)`` float32 RGB ``/ 255``; a grey file as three equal channels."""
    bgr = np.zeros((2, 3, 3), np.uint8)
    bgr[..., 0], bgr[..., 2] = 255, 51          # blue 1, red 0.2
    rgb = read_rgb(_write(tmp_path / "c.png", bgr))
    assert rgb.dtype == np.float32 and rgb.shape == (2, 3, 3)
    assert np.array_equal(rgb[0, 0], np.float32([51, 0, 255]) / np.float32(255))
    grey = read_rgb(_write(tmp_path / "g.png", np.full((2, 3), 128, np.uint8)))
    assert np.array_equal(grey, np.full((2, 3, 3), np.float32(128) / np.float32(255)))


def test_a_mask_is_true_above_127(tmp_path):
    """Mask pixels are True iff their 8-bit value exceeds 127."""
    mask = read_mask(_write(tmp_path / "m.png", np.array([[0, 127, 128, 255]], np.uint8)))
    assert mask.dtype == bool and mask.tolist() == [[False, False, True, True]]


def test_depth_png_is_metres_at_the_given_units_and_zero_stays_zero(tmp_path):
    """A 16-bit depth PNG reads as float32 ``raw / units_per_metre``; 0 (no data) stays 0."""
    raw = np.array([[0, 5000, 65535]], np.uint16)
    depth = read_depth_png(_write(tmp_path / "d.png", raw), 5000.0)
    assert depth.dtype == np.float32 and np.array_equal(depth, raw.astype(np.float32) / np.float32(5000))


def test_an_8_bit_depth_png_is_refused(tmp_path):
    """Depth must be 16-bit one-channel: an 8-bit image is an ImageFileError naming what it is."""
    with pytest.raises(ImageFileError, match="expected a 16-bit one-channel depth PNG, got uint8"):
        read_depth_png(_write(tmp_path / "d.png", np.zeros((2, 2), np.uint8)), 1000.0)


def test_size_is_w_by_h_and_a_wrong_size_names_both(tmp_path):
    """``image_file_size`` is ``(W, H)``; a reader given ``size = (W, H)`` refuses another size, naming both."""
    path = _write(tmp_path / "s.png", np.zeros((2, 3, 3), np.uint8))
    assert image_file_size(path) == (3, 2)
    assert read_rgb(path, (3, 2)).shape == (2, 3, 3)
    with pytest.raises(ImageFileError, match="size 3x2, expected 2x3"):
        read_rgb(path, (2, 3))


@pytest.mark.parametrize("content, message", [(None, "missing image"), (b"", "unreadable image"), (b"not a png", "unreadable image")])
def test_missing_empty_or_garbled_files_are_named(tmp_path, content, message):
    """A missing, empty or undecodable file is an ImageFileError with the file's path."""
    path = tmp_path / "x.png"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ImageFileError, match=f"{message} .*x.png"):
        read_mask(path)


def test_decoder_complaint_drops_the_source_location_and_code():
    """Of an OpenCV message only its complaint is kept (the last line, after the location and code)."""
    e = Exception("OpenCV(4.9.0) /io/loadsave.cpp:80: error: (-215:Assertion failed) pixels <= CV_IO_MAX_IMAGE_PIXELS "
                  "in function 'validateInputImageSize'\n")
    assert decoder_complaint(e) == "pixels <= CV_IO_MAX_IMAGE_PIXELS in function 'validateInputImageSize'"
    assert decoder_complaint(ValueError("")) == "ValueError"


def test_a_folder_whose_name_is_not_utf8_is_read(tmp_path):
    """Linux accepts any bytes but / and NUL in a name; cv2.imread took the path as UTF-8 text and
    crashed (exit 139) on such a folder.  Images are now read by Python and decoded by OpenCV."""
    folder = os.path.join(os.fsencode(tmp_path), b"caf\xe9")   # Latin-1 e-acute: not UTF-8
    os.mkdir(folder)
    img = (np.arange(24 * 16 * 3) % 251).astype(np.uint8).reshape(16, 24, 3)
    ok, buf = cv2.imencode(".png", img)
    assert ok
    with open(os.path.join(folder, b"000000.png"), "wb") as f:
        f.write(buf.tobytes())
    path = Path(os.fsdecode(os.path.join(folder, b"000000.png")))   # surrogate-escaped str, as os.listdir gives
    np.testing.assert_array_equal(read_rgb(path, (24, 16)), img[..., ::-1].astype(np.float32) / np.float32(255))
