"""Accuracy of a trained Depth-CNN over a whole sequence (the AbsRel above the network rows).

:func:`sequence_depth_metrics` runs ``DepthNet.predict`` at the sequence's native resolution on every
frame with ground-truth depth and pools :func:`docvo.metrics.depth.depth_errors` over all valid
pixels (ground truth in the network's ``[min_depth, max_depth]``).
"""

from __future__ import annotations

import numpy as np
import torch

from docvo.data.sequence import Sequence
from docvo.metrics.depth import depth_errors
from docvo.networks.depth_net import DepthNet
from docvo.vo.depth_sources import image_batch


@torch.no_grad()
def sequence_depth_metrics(depth_net: DepthNet, sequence: Sequence) -> dict[str, float]:
    """Depth AbsRel (metric and median-scaled) of ``depth_net.predict`` over every frame of ``sequence``
    with ground truth, at the sequence's native resolution, pooled over all valid pixels; also the
    pixel count."""
    c = depth_net.config
    abs_rel = abs_rel_med = count = 0.0
    for i in range(len(sequence)):
        gt = sequence.depth(i)
        if gt is None:
            continue
        image = image_batch(sequence.image(i))
        depth, _ = depth_net.predict(image)
        a, am, n = depth_errors(depth, torch.from_numpy(np.asarray(gt, np.float32))[None, None], c.min_depth, c.max_depth)
        abs_rel, abs_rel_med, count = abs_rel + float(a), abs_rel_med + float(am), count + float(n)
    if count == 0:
        raise ValueError("sequence has no ground-truth depth in the network's range")
    return {"abs_rel": abs_rel / count, "abs_rel_median_scaled": abs_rel_med / count, "pixels": count}
