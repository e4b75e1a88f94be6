"""docvo render: its option values repeat sim's (sim is not imported to build the parser), and a
rendered directory runs."""

import dataclasses

import pytest

import sim.gl
import sim.render
import sim.scenes
import sim.sequence
import sim.variants
import sim.writer
from docvo.cli import main
from docvo.cli.options import CHANNELS, DEPTH_FORMATS, GL_PLATFORMS, SCENE_VARIANTS, SCENES, SHADINGS, STEREO_BASELINE


def test_render_options_match_sim():
    """The shading and GL-platform choices, the scene list of the help and the default baseline are sim's."""
    assert SHADINGS == sim.render.SHADINGS
    assert GL_PLATFORMS == sim.gl.PLATFORMS
    assert list(SCENES) == sim.scenes.list_scenes()
    assert list(SCENE_VARIANTS) == sim.variants.list_variants()
    assert CHANNELS == sim.writer.CHANNELS and DEPTH_FORMATS == sim.writer.DEPTH_FORMATS
    baseline = next(f for f in dataclasses.fields(sim.sequence.SequenceOptions) if f.name == "baseline")
    assert STEREO_BASELINE == baseline.default
    assert SHADINGS[0] == next(f for f in dataclasses.fields(sim.sequence.SequenceOptions) if f.name == "shading").default


def test_unknown_scene_is_one_line(capsys, tmp_path):
    assert main(["render", "--scene", "moon", "--frames", "2", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo render: error: unknown scene 'moon'")


@pytest.mark.gl
def test_render_then_run(tmp_path, capsys):
    data = tmp_path / "street"
    assert main(["render", "--scene", "street", "--frames", "4", "--size", "64x32", "--out", str(data)]) == 0
    out = tmp_path / "out"
    assert main(["run", str(data), "--method", "none", "doc", "--out", str(out), "--no-progress", "--lengths", "1"]) == 0
    assert (out / "trajectory_doc.kitti.txt").is_file()


def test_unknown_channel_is_one_line(capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        main(["render", "--channels", "rgb,lidar", "--frames", "2", "--out", str(tmp_path / "o")])
    assert e.value.code == 2 and "unknown channel(s) lidar; choose from rgb, depth" in capsys.readouterr().err


@pytest.mark.gl
def test_render_a_frame_range_with_some_channels_and_kitti_depth(tmp_path, capsys):
    """--first 2 --frames 3 gives frames 2-4 of the 5-frame sequence (images equal, depth to KITTI's
    1/256 m, poses re-based, times kept); only the channels asked for are written, and the reader
    and --depth dir: read the 16-bit depth in its own units."""
    import numpy as np

    from docvo.data.kitti import KittiSequence
    from docvo.vo.depth_sources import DirectoryDepth

    common = ["--scene", "boxes", "--size", "64x24", "--seed", "3", "--mono", "--no-progress"]
    assert main(["render", *common, "--frames", "5", "--out", str(tmp_path / "full")]) == 0
    assert main(["render", *common, "--frames", "3", "--first", "2", "--channels", "rgb,depth,explainable",
                 "--depth-format", "png16", "--out", str(tmp_path / "part")]) == 0
    assert "frames 2..4" in capsys.readouterr().out
    full, part = KittiSequence(tmp_path / "full"), KittiSequence(tmp_path / "part")
    assert len(part) == 3 and part.meta["first_frame"] == 2 and part.meta["depth_format"] == "png16"
    assert sorted(p.name for p in (tmp_path / "part").iterdir() if p.is_dir()) == ["depth", "explainable", "image_2"]
    for i in range(3):
        assert np.array_equal(part.image(i), full.image(i + 2))
        np.testing.assert_allclose(part.depth(i), full.depth(i + 2), atol=0.5 / 256 + 1e-6)
        assert np.array_equal(part.explainable_mask(i), full.explainable_mask(i + 2))
        assert part.dynamic_mask(i) is None and part.flow(max(i, 1)) is None
    rebased = np.linalg.inv(full.poses[2]) @ full.poses[2:]
    np.testing.assert_allclose(part.poses, rebased, atol=1e-9)
    np.testing.assert_allclose(part.times, full.times[2:], atol=1e-9)
    np.testing.assert_allclose(DirectoryDepth(tmp_path / "part" / "depth").depth(1), part.depth(1))
