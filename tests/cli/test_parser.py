"""The docvo parser: help for every command, defaults and choices taken from the library, and a
light start (``docvo --help`` and ``docvo eval`` load neither torch, sim nor matplotlib)."""

import dataclasses
import re
import subprocess
import sys

import pytest

from docvo.cli import COMMANDS, build_parser, main
from docvo.correction.config import LOSSES, OCCLUSION_FORMS, OPTIMIZERS, DOCConfig
from docvo.study.registry import PRESETS
from docvo.training.config import PRESETS as TRAIN_PRESETS
from docvo.vo.default_rows import METHODS
from docvo.vo.settings import ExperimentSettings, PoseNoise


@pytest.mark.parametrize("command", [[]] + [[c] for c in COMMANDS])
def test_help_exits_zero(command, capsys):
    """Every command prints its help (with defaults for run and demo) and exits 0."""
    with pytest.raises(SystemExit) as e:
        main(command + ["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert "usage: docvo" in text
    if command in (["run"], ["demo"]):
        assert "--lr-translation" in text and "(default: " in text


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_only_defaults_worth_showing(command):
    """Every option has a help text, and no help reads "(default: None)", "(default: False)" or
    names a default twice."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    text = sub.format_help()
    assert "(default: None)" not in text and "(default: False)" not in text
    assert not re.search(r"\(default: [^)]*\)\s*\(default:", text), text
    for action in sub._actions:
        assert action.help, f"docvo {command} {'/'.join(action.option_strings) or action.dest} has no help"


def test_start_is_light(tmp_path):
    """``docvo --help`` and a whole ``docvo eval`` import none of torch, sim or matplotlib."""
    code = (
        "import sys\n"
        "from docvo.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "from docvo.data.trajectory_files import write_kitti\n"
        "import numpy as np\n"
        "T = np.tile(np.eye(4), (20, 1, 1)); T[:, 2, 3] = np.arange(20)\n"
        f"write_kitti({str(tmp_path / 'gt.txt')!r}, T)\n"
        f"assert main(['eval', {str(tmp_path / 'gt.txt')!r}, {str(tmp_path / 'gt.txt')!r}, '--lengths', '5']) == 0\n"
        "print('LOADED', [m for m in ('torch', 'sim', 'matplotlib') if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "LOADED []"


def subparser(name: str):
    args = {"run": ["run", "analytic"], "demo": ["demo"], "study": ["study", "--preset", "basin"],
            "train": ["train", "--data", "d", "--out", "o"]}[name]
    return build_parser().parse_args(args)


def test_run_and_demo_defaults_are_the_librarys():
    """Options of run and demo default to DOCConfig's, ExperimentSettings' and PoseNoise's fields."""
    config, settings, noise = DOCConfig(), ExperimentSettings(), PoseNoise()
    for name in ("run", "demo"):
        args = subparser(name)
        for field in ("lr", "lr_translation", "iterations", "loss", "occlusion_form", "prev_lr_scale", "alpha", "optimizer",
                      "pyramid_levels"):
            assert getattr(args, field) == getattr(config, field), field
        assert not args.no_occlusion_mask and config.occlusion_mask
        assert not args.no_explainability_mask and config.explainability_mask
        for field in ("init", "depth", "checkpoint", "depth_sigma", "depth_scale_bias", "error_map_frames", "map_stride"):
            assert getattr(args, field) == getattr(settings, field), field
        assert args.align == settings.alignment and args.lengths is None and settings.segment_lengths is None
        assert (args.pose_scale_bias, args.pose_rotation_deg, args.pose_translation_m) == dataclasses.astuple(noise)
    assert subparser("run").method == list(METHODS)


def choices(argv: list[str], capsys) -> tuple[str, ...]:
    """The choices a parser error on ``argv`` (ending in a bad value) lists."""
    with pytest.raises(SystemExit):
        main(argv)
    listed = capsys.readouterr().err.split("(choose from ", 1)[1].split(")", 1)[0]
    return tuple(c.strip().strip("'") for c in listed.split(","))


def test_choices_are_the_librarys(capsys):
    """--loss, --occlusion-form, --optimizer, study --preset and train --config offer exactly the
    library's names (the old help listed 5 of the 7 presets); run --method also takes import paths,
    and an unknown one is refused naming the library's methods."""
    assert main(["run", "analytic", "--method", "x"]) == 1
    assert f"choose from {', '.join(METHODS)} or give an import path" in capsys.readouterr().err
    assert choices(["run", "analytic", "--loss", "x"], capsys) == LOSSES
    assert choices(["demo", "--occlusion-form", "x"], capsys) == OCCLUSION_FORMS
    assert choices(["demo", "--optimizer", "x"], capsys) == OPTIMIZERS
    assert choices(["study", "--preset", "x"], capsys) == tuple(PRESETS)
    assert choices(["train", "--data", "d", "--out", "o", "--config", "x"], capsys) == tuple(TRAIN_PRESETS)


def test_unknown_method_is_one_line(capsys):
    """An unknown method (neither built-in nor an import path): exit 1, one line naming it and the forms."""
    assert main(["run", "analytic", "--method", "dso"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown method(s) ['dso']" in err[0] and "import path" in err[0]


def test_version_is_the_installed_one(capsys):
    """``docvo --version`` prints the version pyproject.toml gives and exits 0."""
    from importlib.metadata import version

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"docvo {version('docvo')}"


def test_quiet_prints_nothing_and_writes_everything(capsys, tmp_path):
    """-q before or after the command: no stdout (no progress bars), the outputs all written."""
    for argv in (["-q", "run"], ["run", "-q"]):
        out = tmp_path / argv[0].strip("-")
        assert main([*argv, "analytic", "--frames", "3", "--working-size", "32x16", "--method", "none", "--lengths", "1",
                     "--out", str(out)]) == 0
        captured = capsys.readouterr()
        assert captured.out == "" and "\r" not in captured.err
        assert (out / "metrics.json").is_file()


def test_verbose_shows_a_user_errors_traceback(capsys, tmp_path):
    argv = ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--lr", "0", "--out", str(tmp_path)]
    assert main(argv) == 1
    assert "Traceback" not in capsys.readouterr().err
    assert main(["-v", *argv]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("docvo run: error: ")


def test_quiet_and_verbose_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as e:
        main(["-q", "eval", "a", "b", "-v"])
    assert e.value.code == 2
