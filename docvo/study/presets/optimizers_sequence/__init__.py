"""``optimizers-sequence``: DOC and DOC+ over whole rendered ``street`` and ``room`` sequences (RTE,
RRE, ATE) per optimiser (Adam, Gauss-Newton, Levenberg-Marquardt), each on one level and on a
coarse-to-fine pyramid, from seeded noisy initial poses at the demo's noise and at three times its
random part.  ``cell``: every run of one (scene, seed) cell; ``report``:
``optimizers_sequence.{json,csv,md,png}`` and ``timings.json`` from the cells."""
