"""Depth sources: seeded noisy ground truth that keeps invalid pixels, and depth directories."""

import cv2
import numpy as np
import pytest

from docvo.vo.depth_sources import DepthSourceError, DirectoryDepth, NoisyGroundTruthDepth, depth_source_from_spec


def test_noisy_depth_is_seeded_and_keeps_invalid(corridor):
    a = NoisyGroundTruthDepth(corridor, sigma=0.1, seed=2)
    d, d2, gt = a.depth(3), NoisyGroundTruthDepth(corridor, sigma=0.1, seed=2).depth(3), corridor.depth(3)
    np.testing.assert_array_equal(d, d2)
    assert np.all((d == 0) == (gt == 0))
    ratio = d[gt > 0] / gt[gt > 0]
    assert 0.05 < np.log(ratio).std() < 0.15
    biased = NoisyGroundTruthDepth(corridor, sigma=0.0, scale_bias=0.2).depth(3)
    np.testing.assert_allclose(biased, 1.2 * gt, rtol=1e-6)


def test_directory_depth(corridor, tmp_path):
    d0, d1 = corridor.depth(0), corridor.depth(1)
    np.save(tmp_path / "000000.npy", d0)
    cv2.imwrite(str(tmp_path / "000001.png"), np.round(d1 * 1000).astype(np.uint16))
    src = DirectoryDepth(tmp_path)
    np.testing.assert_array_equal(src.depth(0), d0)
    np.testing.assert_allclose(src.depth(1), d1, atol=6e-4)
    with pytest.raises(DepthSourceError, match="2 depth maps for 12 frames"):
        depth_source_from_spec(f"dir:{tmp_path}", corridor)
    cv2.imwrite(str(tmp_path / "000002.png"), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(DepthSourceError, match="16-bit"):
        DirectoryDepth(tmp_path).depth(2)
    with pytest.raises(FileNotFoundError):
        DirectoryDepth(tmp_path / "missing")


def test_a_png_folder_is_read_in_the_unit_its_units_json_states(tmp_path):
    """A depth folder copied out of a png16 render keeps its unit in units.json (1/256 m, not the
    millimetres of an unlabelled PNG folder); a units.json that states no usable unit is refused,
    naming the file (issue 37, class 4)."""
    depth = np.full((4, 6), 3.0, np.float32)
    cv2.imwrite(str(tmp_path / "000000.png"), np.round(depth * 256).astype(np.uint16))
    (tmp_path / "units.json").write_text('{"depth_format": "png16", "units_per_metre": 256.0}')
    np.testing.assert_array_equal(DirectoryDepth(tmp_path).depth(0), depth)
    for bad in ('{"units_per_metre": 0}', '{"units_per_metre": "mm"}', '{"unit": 256}', "not json"):
        (tmp_path / "units.json").write_text(bad)
        with pytest.raises(DepthSourceError, match=f"{tmp_path / 'units.json'}"):
            DirectoryDepth(tmp_path)
