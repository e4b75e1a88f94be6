"""``masks``: the success rate over a perturbation table (rotation, translation, combined) under no
mask, each occlusion form (and ``d_m``), explainability (ground truth) and both, on the street with
moving cars and on the mask variants of :mod:`sim.variants` (near occluders, traffic).  How well
each mask finds what it removes is the ``mask-quality`` preset's.  ``cell``: the work of one
(scene, seed) cell; ``report``: the outputs from the cells, with the verdict on "masks help"."""
