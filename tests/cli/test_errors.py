"""Error reporting: documented user errors are one line and exit 1; a bug (TypeError, KeyError,
an ImportError inside docvo) escapes with its traceback; messages get the option they name."""

import pytest

import docvo.vo.experiment
from docvo.cli import main
from docvo.cli.errors import error_line, is_user_error, named_option
from docvo.errors import DataFormatError
from sim.gl import GLUnavailableError

RUN = ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--no-progress", "--method", "none", "--lengths", "1"]


@pytest.mark.parametrize("error", [DataFormatError("a.txt:1: bad"), ValueError("x must be > 0"), FileNotFoundError("a.txt"),
                                   PermissionError("out"), GLUnavailableError("no EGL"),
                                   ModuleNotFoundError("No module named 'pyrender'", name="pyrender")])
def test_user_errors(error):
    assert is_user_error(error)


@pytest.mark.parametrize("error", [TypeError("f() got an unexpected keyword"), KeyError("x"), AttributeError("y"),
                                   RuntimeError("CUDA out of memory"), IndexError("3"),
                                   ImportError("cannot import name 'f' from 'docvo.vo.pipeline'", name="docvo.vo.pipeline"),
                                   ModuleNotFoundError("No module named 'sim.io'", name="sim.io")])
def test_bugs_are_not_user_errors(error):
    assert not is_user_error(error)


@pytest.mark.parametrize("error", [TypeError("a bug"), KeyError("a bug")])
def test_a_bug_escapes_with_its_traceback(error, monkeypatch, tmp_path, capsys):
    """A TypeError raised while a command runs is not reported as bad input: it propagates."""
    def broken(*args, **kwargs):
        raise error

    monkeypatch.setattr(docvo.vo.experiment, "run_experiment", broken)
    with pytest.raises(type(error)):
        main([*RUN, "--out", str(tmp_path)])
    assert "error:" not in capsys.readouterr().err


OPTIONS = {"map_stride": "--map-stride", "lengths": "--lengths", "resume": "--resume", "lr": "--lr", "threads": "--threads"}


@pytest.mark.parametrize("message,option", [
    ("map_stride must be >= 1, got 0", "--map-stride"),
    ("segment_lengths must be distinct positive finite numbers", "--lengths"),
    ("DOCConfig.lr must be a positive finite number", "--lr"),
    ("num_threads must be >= 0", "--threads"),
    ("out/checkpoint.pt exists: pass resume=True or choose another output directory", "--resume"),
    ("unknown depth source 'lidar'", None),
    ("lr.txt: no such trajectory file", None),
    ("alpha must be in [0, 1]", None),  # not an option of this command
    ("lr noise is high", None),  # a leading noun, not an argument
    ("init='gt-noisy' needs ground-truth poses", None),  # init is not an option here
])
def test_named_option(message, option):
    assert named_option(message, OPTIONS) == option


def test_error_line():
    """One line naming the command; the option appended once, not where the message already has it."""
    assert error_line("run", ValueError("map_stride must be >= 1,\n got 0"), OPTIONS) == \
        "docvo run: error: map_stride must be >= 1, got 0 (--map-stride)"
    assert error_line("run", ValueError("--threads must be >= 1"), OPTIONS) == "docvo run: error: --threads must be >= 1"
