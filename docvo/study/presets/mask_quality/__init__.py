"""``mask-quality``: precision and recall of every DOC mask against the renderer's exact masks, per
scene variant, as means over (variant, seed) cells with t intervals; plus the share of pixels
each phenomenon covers (occluded within ``d_m``, dynamic, glossy), so a reader sees it is present.

Masks measured (:mod:`docvo.study.mask_scoring`): the printed and compensated occlusion forms with
``d_m`` = 2, 5, 10 m and none; the truncation ``M_std``; and the explainability output of the
shipped Depth-CNN (:data:`docvo.networks.config.SHIPPED_CHECKPOINT`, trained on street seeds 1-3 at
416x128), when that file is present.  Every pair ``(i-1, i)`` of a cell's sequence counts, at the true pose.

``cell``: the mask counts of one (scene, seed) cell; ``report``: the tables and figure from the cells.
"""
