"""The library's documented errors: what a caller may catch, and what a command line reports as a
user's mistake rather than a bug.

Every error here subclasses ``ValueError``, so code written against the older per-format classes
keeps catching them; the message always names the file (and line, where there is one) or the
argument that is wrong.
"""

from __future__ import annotations


class DataFormatError(ValueError):
    """A data file or dataset layout is missing, unreadable or malformed; the message names the file
    (and the line, where the format has lines). Base of every per-format error in :mod:`docvo.data`."""
