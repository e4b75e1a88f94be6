"""Damaged files for reader tests (docvo.testing.damaged_files): a PNG well-formed up to its data,
whose header claims a size the few bytes of data cannot hold, so a decoder must report it."""

import struct
import zlib

import cv2
import numpy as np
import pytest

from docvo.testing.damaged_files import png_claiming_size


def test_png_has_a_valid_signature_and_header_claiming_the_size():
    """PNG signature, an IHDR chunk with the claimed width and height (8-bit RGB) and a correct CRC."""
    data = png_claiming_size(123, 45)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    length, = struct.unpack(">I", data[8:12])
    header = data[16:16 + length]
    assert struct.unpack(">IIBB", header[:10]) == (123, 45, 8, 2)
    assert struct.unpack(">I", data[16 + length:20 + length])[0] == zlib.crc32(b"IHDR" + header)
    assert data.endswith(b"IEND" + struct.pack(">I", zlib.crc32(b"IEND")))


def test_opencv_cannot_decode_it():
    """Claiming 100000 x 100000 pixels (past OpenCV's pixel limit), ``cv2.imdecode`` raises instead of
    returning an image (the case the readers' tests use)."""
    with pytest.raises(cv2.error):
        cv2.imdecode(np.frombuffer(png_claiming_size(100000, 100000), np.uint8), cv2.IMREAD_UNCHANGED)
