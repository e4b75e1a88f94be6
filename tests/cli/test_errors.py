"""Error reporting: documented user errors are one line and exit 1; a bug (TypeError, KeyError,
RuntimeError, an ImportError inside docvo) prints its traceback and a request to report it and exits
70; running out of memory is one line that says what to reduce; messages get the option they name."""

import pytest

import docvo.vo.experiment
from docvo.cli import main
from docvo.cli.errors import error_line, is_user_error, named_option
from docvo.errors import DataFormatError
from sim.gl import GLUnavailableError

RUN = ["run", "analytic", "--frames", "3", "--working-size", "32x16", "--no-progress", "--method", "none", "--lengths", "1"]


@pytest.mark.parametrize("error", [DataFormatError("a.txt:1: bad"), ValueError("x must be > 0"), FileNotFoundError("a.txt"),
                                   PermissionError("out"), GLUnavailableError("no EGL"), MemoryError(),
                                   ModuleNotFoundError("No module named 'pyrender'", name="pyrender")])
def test_user_errors(error):
    assert is_user_error(error)


@pytest.mark.parametrize("error", [TypeError("f() got an unexpected keyword"), KeyError("x"), AttributeError("y"),
                                   RuntimeError("CUDA out of memory"), IndexError("3"),
                                   ImportError("cannot import name 'f' from 'docvo.vo.pipeline'", name="docvo.vo.pipeline"),
                                   ModuleNotFoundError("No module named 'sim.io'", name="sim.io")])
def test_bugs_are_not_user_errors(error):
    assert not is_user_error(error)


@pytest.mark.parametrize("error", [TypeError("a bug"), KeyError("a bug"), RuntimeError("a bug"), RecursionError("a bug")])
def test_a_bug_prints_its_traceback_and_a_request_to_report_it(error, monkeypatch, tmp_path, capsys):
    """An exception that is not a documented user error is not dressed up as bad input: its
    traceback, then one line saying it is a bug and to report it, exit status 70."""
    def broken(*args, **kwargs):
        raise error

    monkeypatch.setattr(docvo.vo.experiment, "run_experiment", broken)
    assert main([*RUN, "--out", str(tmp_path)]) == 70
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and f"{type(error).__name__}: " in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"docvo run: internal error ({type(error).__name__}): this is a bug in docvo") and "report" in last
    assert "error:" not in err


def test_running_out_of_memory_is_one_line_saying_what_to_reduce(monkeypatch, tmp_path, capsys):
    def too_big(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(docvo.vo.experiment, "run_experiment", too_big)
    assert main([*RUN, "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo run: error: out of memory") and "reduce" in err[0], err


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
