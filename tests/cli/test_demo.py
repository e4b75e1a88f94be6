"""docvo demo: where sim cannot render, the demo runs on the analytic corridor and says so."""

import sim.sequence

from docvo.cli import main


def test_demo_falls_back_to_the_analytic_corridor(capsys, tmp_path, monkeypatch):
    def broken_render(*args, **kwargs):
        raise NotImplementedError("street is not written yet")

    monkeypatch.setattr(sim.sequence, "render_to_directory", broken_render)
    argv = ["demo", "--frames", "5", "--size", "64x24", "--data", str(tmp_path / "data"), "--out", str(tmp_path / "out"),
            "--no-progress", "--error-map-frames", "0", "--lengths", "1", "2", "--no-networks"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "analytic ray-cast corridor" in captured.err and "street is not written yet" in captured.err
    assert "DOC+" in captured.out
    assert (tmp_path / "out" / "metrics.json").is_file()
