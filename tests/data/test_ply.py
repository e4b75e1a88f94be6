"""docvo.data.ply.write_ply: the binary little-endian PLY header and records, read back field by field."""

from __future__ import annotations

import numpy as np
import pytest

from docvo.data.ply import write_ply


def read_ply(path) -> tuple[list[str], np.ndarray]:
    """Header lines and the vertex records of a file write_ply wrote."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    dtype = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")]
    return data[:end].decode("ascii").splitlines(), np.frombuffer(data[end:], dtype=dtype)


def test_points_and_colours_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    points = rng.normal(size=(5, 3))
    colors = rng.integers(0, 256, (5, 3), dtype=np.uint8)
    write_ply(tmp_path / "m.ply", points, colors, comment="frames 0..4")
    header, rec = read_ply(tmp_path / "m.ply")
    assert header == ["ply", "format binary_little_endian 1.0", "comment frames 0..4", "element vertex 5",
                      "property float x", "property float y", "property float z",
                      "property uchar red", "property uchar green", "property uchar blue", "end_header"]
    assert np.array_equal(np.stack([rec["x"], rec["y"], rec["z"]], 1), points.astype(np.float32))
    assert np.array_equal(np.stack([rec["r"], rec["g"], rec["b"]], 1), colors)


def test_empty_cloud_and_no_comment(tmp_path):
    write_ply(tmp_path / "e.ply", np.zeros((0, 3)), np.zeros((0, 3), np.uint8))
    header, rec = read_ply(tmp_path / "e.ply")
    assert "element vertex 0" in header and not any(h.startswith("comment") for h in header) and rec.size == 0


@pytest.mark.parametrize("points, colors, comment, message", [
    (np.zeros((3, 2)), np.zeros((3, 2), np.uint8), None, "expected points"),
    (np.zeros((3, 3)), np.zeros((2, 3), np.uint8), None, "expected points"),
    (np.zeros((1, 3)), np.zeros((1, 3), np.uint8), "two\nlines", "one line"),
])
def test_bad_input_is_refused_and_nothing_written(tmp_path, points, colors, comment, message):
    with pytest.raises(ValueError, match=message):
        write_ply(tmp_path / "bad.ply", points, colors, comment)
    assert not (tmp_path / "bad.ply").exists()
