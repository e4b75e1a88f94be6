"""docvo render: its option values repeat sim's (sim is not imported to build the parser), and a
rendered directory runs."""

import dataclasses

import pytest

import sim.gl
import sim.render
import sim.scenes
import sim.sequence
import sim.variants
from docvo.cli import main
from docvo.cli.options import GL_PLATFORMS, SCENE_VARIANTS, SCENES, SHADINGS, STEREO_BASELINE


def test_render_options_match_sim():
    """The shading and GL-platform choices, the scene list of the help and the default baseline are sim's."""
    assert SHADINGS == sim.render.SHADINGS
    assert GL_PLATFORMS == sim.gl.PLATFORMS
    assert list(SCENES) == sim.scenes.list_scenes()
    assert list(SCENE_VARIANTS) == sim.variants.list_variants()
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
