"""``equal-time-sequence``: DOC over whole rendered ``street`` and ``room`` sequences with Adam (the
paper's 20 iterations, 60 and 100), Gauss-Newton and Levenberg-Marquardt on a 3-level pyramid: each
row's accuracy (RTE, RRE, ATE) beside its wall time per frame, and each second-order row judged
against the Adam row that took at least as long (the rule of
:data:`docvo.study.presets.optimizers.report.EQUAL_TIME_RULE`, on sequences); writes
``equal_time_sequence.{json,csv,md,png}``.  ``cell``: every run of one (scene, seed) cell, timed;
``report``: the means, pairings and verdicts from the cells."""
