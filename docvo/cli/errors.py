"""Which exceptions a ``docvo`` command reports as the user's mistake, and how.

A user error is one line on stderr, ``docvo COMMAND: error: MESSAGE``, and exit status 1. User errors
are the library's documented ones: :class:`docvo.errors.DataFormatError` (a bad file or layout) and
every other ``ValueError`` (validation of an argument), ``OSError`` (a missing or unwritable file),
:class:`sim.gl.GLUnavailableError` (no off-screen OpenGL here), an ``ImportError`` for a missing
optional package, a :class:`docvo.correction.method_interface.MethodError` (a plug-in method that breaks
the method interface: the message names it), and a campaign cell's :class:`docvo.study.execution.TaskFailed` caused by one of
these (the message names the cell), and a ``MemoryError`` (the work did not fit this machine: the
line says so and what to reduce).  Anything else (``TypeError``, ``KeyError``, ``AttributeError``,
``RuntimeError``, an ``ImportError`` inside docvo or sim, ...) is a bug: the command prints its
traceback, then :func:`bug_line` (a request to report it), and exits with status 70.

Library messages name the library's own arguments (``map_stride must be >= 1``,
``init='gt-noisy' needs ...``); :func:`error_line` appends the command's option for that argument
(``(--map-stride)``), found with :func:`option_names` and :data:`LIBRARY_ARGUMENTS`.
"""

from __future__ import annotations

import argparse
import re
import sys

#: Library argument names that a command's option spells differently (library name -> option dest).
LIBRARY_ARGUMENTS: dict[str, str] = {
    "segment_lengths": "lengths",
    "n_frames": "frames",
    "num_threads": "threads",
    "scale_bias": "pose_scale_bias",
    "rotation_deg": "pose_rotation_deg",
    "translation_m": "pose_translation_m",
    "occlusion_mask": "no_occlusion_mask",
    "explainability_mask": "no_explainability_mask",
    "pair_frames": "pairs",
    "scene_params": "scene_param",
}

#: The argument a message names: a leading ``name`` or ``Class.name`` followed by ``must``, ``is`` or
#: ``=`` (``map_stride must be >= 1``, ``init='gt-noisy' needs ...``), else the first ``name=`` in it
#: (``pass resume=True``).  A leading noun ("scene 'moon' ...", "depth noise sigma ...") is not one.
_LEADING = re.compile(r"^(?:[A-Za-z_]\w*\.)?([A-Za-z_]\w*)(?= must\b| is\b|=)")
_ASSIGNED = re.compile(r"(?<![\w.-])([A-Za-z_]\w*)=")

#: Packages whose ImportError is a bug of this repository, not a missing optional package.
_OWN_PACKAGES = ("docvo", "sim")


def option_names(parser: argparse.ArgumentParser) -> dict[str, str]:
    """Option dest -> its long flag (``"map_stride" -> "--map-stride"``) for every option of ``parser``."""
    names: dict[str, str] = {}
    for action in parser._actions:  # argparse has no public accessor for its actions
        if action.option_strings and action.dest != "help":
            names[action.dest] = max(action.option_strings, key=len)
    return names


def named_option(message: str, options: dict[str, str]) -> str | None:
    """The option of the library argument ``message`` names first (see the module docstring), if any."""
    leading = _LEADING.match(message)
    candidates = [leading.group(1)] if leading else []
    assigned = _ASSIGNED.search(message)
    if assigned:
        candidates.append(assigned.group(1))
    for name in candidates:
        dest = LIBRARY_ARGUMENTS.get(name, name)
        if dest in options:
            return options[dest]
    return None


def is_user_error(error: BaseException) -> bool:
    """True for the documented user errors of the module docstring."""
    if isinstance(error, (ValueError, OSError, MemoryError)):  # DataFormatError is a ValueError
        return True
    execution = sys.modules.get("docvo.study.execution")  # a campaign's cell that failed on bad input
    if execution is not None and isinstance(error, execution.TaskFailed) and error.__cause__ is not None:
        return is_user_error(error.__cause__)
    if isinstance(error, ImportError):
        return (error.name or "").split(".")[0] not in _OWN_PACKAGES
    method = sys.modules.get("docvo.correction.method_interface")  # a plug-in method that broke the interface
    if method is not None and isinstance(error, method.MethodError):
        return True
    gl = sys.modules.get("sim.gl")  # a GLUnavailableError can only exist once sim.gl was imported
    return gl is not None and isinstance(error, gl.GLUnavailableError)


#: Exit status of a bug (``EX_SOFTWARE`` of BSD's sysexits.h: an internal software error).
BUG_STATUS = 70


def bug_line(command: str, error: BaseException) -> str:
    """The line printed after a bug's traceback: it is docvo's fault, and how to report it."""
    return (f"docvo {command}: internal error ({type(error).__name__}): this is a bug in docvo, not a problem "
            "with your input or files. Please report it with the command line and the traceback above.")


def error_line(command: str, error: BaseException, options: dict[str, str]) -> str:
    """``docvo COMMAND: error: MESSAGE`` on one line, with the option the message names appended."""
    if isinstance(error, MemoryError):
        return (f"docvo {command}: error: out of memory ({str(error) or 'MemoryError'}): the work does not fit this "
                "machine; reduce the image size, batch size, trials or frames")
    message = " ".join(str(error).split()) or type(error).__name__
    option = named_option(message, options)
    if option is not None and option not in message:
        message = f"{message} ({option})"
    message += "".join(f"; {note}" for note in getattr(error, "__notes__", ()))  # e.g. where a rerun's partial output is
    return f"docvo {command}: error: {message}"
