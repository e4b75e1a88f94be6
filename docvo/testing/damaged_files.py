"""Files that are well-formed enough to reach a decoder and then break it: for testing that a
reader reports the file instead of crashing."""

from __future__ import annotations

import struct
import zlib


def png_claiming_size(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width x height`` RGB pixels over a few bytes of data (past
    OpenCV's pixel limit, ``cv2.imdecode`` raises ``cv2.error`` instead of returning ``None``)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\0" * 10)) + chunk(b"IEND", b"")
