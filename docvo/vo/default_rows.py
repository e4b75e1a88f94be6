"""The default rows of a run: the built-in visual-odometry methods it compares and their labels
(torch-free: the CLI derives its choices from here).

* ``none``: the initial relative poses as they come (the noisy-initialisation / Pose-CNN baseline).
* ``doc``: every pair ``(i-1, i)`` refined by DOC.
* ``doc+``: the first pair by DOC, then every triplet ``(i-2, i-1, i)`` by DOC+.

:mod:`docvo.vo.pipeline` runs them; :mod:`docvo.vo.experiment` labels them in its table.
"""

from __future__ import annotations

METHODS: tuple[str, ...] = ("none", "doc", "doc+")

#: Row label of each method in the results table, the log and the figures.
METHOD_LABELS: dict[str, str] = {"none": "initial poses (none)", "doc": "DOC", "doc+": "DOC+"}
