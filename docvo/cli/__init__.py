"""The ``docvo`` command line: ``render``, ``run``, ``eval``, ``demo``, ``study``, ``train`` and ``eval-depth``.

Thin by design (one module per command, as evo's ``main_*.py``): each command parses its options,
loads data and calls the library.  Shared options live in :mod:`docvo.cli.options`, the rules for
reporting errors in :mod:`docvo.cli.errors`.  torch, sim and matplotlib are imported inside the
commands, so ``docvo --help`` and ``docvo eval`` start fast.

Every command takes ``-q/--quiet`` (no progress bars and nothing on stdout: the results are in the
files it writes, errors still on stderr) and ``-v/--verbose`` (the library's log at INFO, Python
warnings, and a user error's traceback above its one line), before or after the command's name.

Exit status: 0 done; 1 a user error (one line on stderr, ``docvo COMMAND: error: ...``, see
:mod:`docvo.cli.errors`); 2 an argument the parser refuses; 130 interrupted (Ctrl-C), keeping the
trajectory written so far.  A bug is not a user error: it prints its traceback and a request to
report it, and exits with status 70.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import traceback
from typing import Sequence

from docvo.cli import demo, eval as evaluate, eval_depth, render, run, study, train
from docvo.cli.errors import BUG_STATUS, bug_line, error_line, is_user_error, option_names
from docvo.cli.options import Formatter, Parser

#: Command name -> its module (``HELP``, ``DESCRIPTION``, ``configure(parser)``, ``run(args) -> int``).
COMMANDS = {"render": render, "run": run, "eval": evaluate, "demo": demo, "study": study, "train": train,
            "eval-depth": eval_depth}


def installed_version() -> str:
    """docvo's version as installed (``pyproject.toml``), or ``unknown`` when it runs uninstalled."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("docvo")
    except PackageNotFoundError:
        return "unknown (not installed)"


def _add_verbosity(p: argparse.ArgumentParser, suffix: str = "") -> None:
    group = p.add_mutually_exclusive_group()
    # before the command's name (suffix "_top") or after it: argparse gives a subcommand's default
    # precedence over the top level's value when both use one name, so they are kept apart
    group.add_argument("-q", "--quiet", action="store_true", dest=f"quiet{suffix}",
                       help="no progress bars and nothing on stdout (results stay in the files; errors on stderr)")
    group.add_argument("-v", "--verbose", action="store_true", dest=f"verbose{suffix}",
                       help="log at INFO, show Python warnings, and a user error's traceback")


def build_parser() -> argparse.ArgumentParser:
    """The ``docvo`` parser; each command's parser sets ``args.command`` and ``args.run``."""
    parser = Parser(prog="docvo", formatter_class=Formatter,
                    description="Deep Online Correction (DOC/DOC+) of monocular visual odometry on rendered sequences.")
    parser.add_argument("--version", action="version", version=f"docvo {installed_version()}")
    _add_verbosity(parser, "_top")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in COMMANDS.items():
        p = sub.add_parser(name, formatter_class=Formatter, help=module.HELP, description=module.DESCRIPTION)
        module.configure(p)
        _add_verbosity(p)
        p.set_defaults(run=module.run, options=option_names(p))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 1 user error, 70 a bug, 130 interrupted; the parser
    exits with 2)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    quiet, verbose = args.quiet or args.quiet_top, args.verbose or args.verbose_top
    if quiet and verbose:
        parser.error("-q/--quiet and -v/--verbose exclude each other")
    if quiet and hasattr(args, "no_progress"):
        args.no_progress = True
    if verbose:
        import logging
        import warnings

        logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
        warnings.simplefilter("default")
    try:
        with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
            return args.run(args)
    except KeyboardInterrupt as e:
        where = "".join(f"; {note}" for note in getattr(e, "__notes__", ()))  # a rerun: where its partial output is
        print(f"docvo: interrupted (trajectories written so far are kept{where})", file=sys.stderr)
        return 130
    except Exception as e:
        if not is_user_error(e):
            traceback.print_exc()
            print(bug_line(args.command, e), file=sys.stderr)
            return BUG_STATUS
        if verbose:
            traceback.print_exc()
        print(error_line(args.command, e, args.options), file=sys.stderr)
        return 1
