"""The library's documented errors: what a caller may catch, and what a command line reports as a
user's mistake rather than a bug.

:class:`DataFormatError` is the one base of every bad-file and bad-layout error (as evo's
``FileInterfaceException``): the readers of :mod:`docvo.data` raise it directly, or one of the few
subclasses a caller catches by name (``docvo.data.trajectory_files.TrajectoryFileError``,
``docvo.data.images.ImageFileError``, ``docvo.metrics.association.AssociationError``).  It subclasses
``ValueError``; the message always names the file (and line, where there is one) or the argument that
is wrong.
"""

from __future__ import annotations


class DataFormatError(ValueError):
    """A data file or dataset layout is missing, unreadable or malformed; the message names the file
    (and the line, where the format has lines)."""
