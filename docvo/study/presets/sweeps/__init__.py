"""``sweeps``: the loss (truncated L1, L1, SSIM), the depth source (exact; log-normal noise of sigma
0.05 and 0.1; a +5 % scale bias), photometric nuisances (exposure change, sensor noise, moving cars)
and the scene (``street``, ``room``) on one shared perturbation table.  ``cell``: every sweep row on
one (scene, seed) cell; ``report``: the outputs from the cells, with verdicts on truncation and SSIM."""
