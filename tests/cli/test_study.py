"""``docvo study`` as a command (docvo.cli.study): its help lists every preset, presets it does not
know and pairs outside the sequence are refused, and without ``--out`` each preset writes to its own
folder, and an unreachable Dask scheduler is one line. Campaigns through the command (reruns, workers, ``--report-only``) are in
``tests/study/test_campaign_cli.py``."""

import socket

import pytest

from docvo.cli import main
from docvo.study.registry import PRESETS, run_preset


def test_top_level_help_lists_every_study_preset(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in PRESETS:
        assert name in text


def test_study_help_lists_every_preset(capsys):
    with pytest.raises(SystemExit):
        main(["study", "--help"])
    text = capsys.readouterr().out
    for name, preset in PRESETS.items():
        assert name in text and preset.description.split()[0] in text


def test_study_help_gives_each_presets_scenes_and_document_from_the_registry(capsys):
    """The description lists, per preset, its default scenes and its document as the registry has them,
    and ``--scene``'s help groups the presets by their default scenes (nothing typed per preset)."""
    with pytest.raises(SystemExit):
        main(["study", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for preset in PRESETS.values():
        assert f"scenes: {' '.join(preset.default_scenes)}; document: {preset.document}" in text
    street = [name for name, p in PRESETS.items() if p.default_scenes == ("street",)]
    assert len(street) > 1 and f"{', '.join(street)}: street;" in text


def test_unknown_preset_and_bad_pairs(tmp_path, capsys):
    """Unknown preset names are refused by the parser; pairs outside the sequence give one error line."""
    with pytest.raises(SystemExit) as e:
        main(["study", "--preset", "nope", "--out", str(tmp_path)])
    assert e.value.code == 2
    assert main(["study", "--preset", "basin", "--frames", "4", "--pairs", "7", "--out", str(tmp_path)]) == 1
    assert "--pairs" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown study preset"):
        run_preset("nope", tmp_path)


@pytest.mark.gl
def test_study_writes_each_preset_to_its_own_default_folder(tmp_path, monkeypatch, capsys, gl_context):
    """Without --out, ``docvo study --preset P`` writes to out/study/P (two presets never share a folder)."""
    monkeypatch.chdir(tmp_path)
    toy = ["--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1", "--no-progress", "--workers", "0"]
    for preset in ("basin", "masks"):
        assert main(["study", "--preset", preset, *toy]) == 0
        assert (tmp_path / "out" / "study" / preset / "summary.json").is_file()
    assert "outputs in out/study/masks/" in capsys.readouterr().out


def test_an_unreachable_scheduler_is_one_clear_line(tmp_path, capsys):
    """A scheduler address nobody listens on: exit 1 and one line naming the address."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    assert main(["study", "--preset", "basin", "--scene", "plane", "--no-progress", "--scheduler", address, "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cannot reach the Dask scheduler at {address}" in err[0], err
