"""``ablation``: the paper's Table III rows (a)-(h) as whole-sequence runs (RTE, RRE, ATE) per
(scene, seed) cell, plus a ``d_m`` sweep of row (f); per scene (or scene variant, :mod:`sim.variants`)
each row's mean over cells with its interval, and the paper's four claims plus the ``d_m`` finding
(``report.CLAIMS``) judged as one family by the rule of :mod:`docvo.study.verdicts` on the paired
differences by cell.  ``cell``: the runs of one cell;
``report``: the means, differences and verdicts from the cells."""
