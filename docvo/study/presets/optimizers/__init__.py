"""``optimizers``: Adam (the paper; also with 40, 60 and 80 iterations), Gauss-Newton and
Levenberg-Marquardt (truncation and Huber IRLS weights), and each optimiser on a 3-level pyramid, on
the basin table; the summary's ``seconds`` give the wall time of each, ``error_vs_time.png`` the
mean error against wall time, and ``equal_time.md`` the second-order pyramid rows against Adam at
equal wall time (:func:`docvo.study.presets.optimizers.report.equal_time`).  ``cell``: every
optimiser row on one (scene, seed) cell; ``report``: the outputs from the cells."""
