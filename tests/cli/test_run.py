"""docvo run: the analytic corridor end to end, options reaching the library, one-line errors."""

import json

import pytest

from docvo.cli import main


def test_run_analytic_end_to_end(capsys, tmp_path):
    out = tmp_path / "run"
    argv = ["run", "analytic", "--frames", "5", "--working-size", "64x24", "--method", "none", "doc",
            "--out", str(out), "--no-progress", "--error-map-frames", "1", "--lengths", "1", "2"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "RTE (%)" in text and "DOC" in text
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics["results"]) == ["none", "doc"]
    assert metrics["parameters"]["working_size"] == [64, 24]


def test_run_passes_optimizer_and_pyramid_to_the_correction(tmp_path):
    """--optimizer and --pyramid-levels reach DOCConfig: metrics.json records them."""
    argv = ["run", "analytic", "--frames", "4", "--working-size", "64x32", "--method", "doc", "--iterations", "2",
            "--optimizer", "gauss-newton", "--pyramid-levels", "2", "--no-progress", "--out", str(tmp_path)]
    assert main(argv) == 0
    config = json.loads((tmp_path / "metrics.json").read_text())["parameters"]["config"]
    assert config["optimizer"] == "gauss-newton" and config["pyramid_levels"] == 2


def one_line_error(capsys, argv):
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo run: error: ")
    return err[0]


def test_errors_are_one_line(capsys, tmp_path):
    assert "no such sequence directory" in one_line_error(capsys, ["run", str(tmp_path / "missing")])
    assert "unknown depth source" in one_line_error(capsys, ["run", "analytic", "--frames", "3", "--working-size", "32x16",
                                                              "--depth", "lidar", "--out", str(tmp_path / "o")])


@pytest.mark.parametrize("argv,message", [
    (["--map-stride", "0"], "map_stride must be >= 1, got 0 (--map-stride)"),
    (["--error-map-frames", "-1"], "error_map_frames must be >= 0, got -1 (--error-map-frames)"),
    (["--lr", "0"], "DOCConfig.lr must be a positive finite number, got 0.0 (--lr)"),
    (["--init", "network"], "(--checkpoint)"),
])
def test_library_messages_get_the_option_they_name(argv, message, capsys, tmp_path):
    """The library names its own argument; the command line adds the option that sets it."""
    err = one_line_error(capsys, ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--no-progress",
                                  "--out", str(tmp_path), *argv])
    assert err.endswith(message), err
