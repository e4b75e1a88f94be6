"""Validation: loss terms on held-out frames, and accuracy against ground truth where it exists.

* Depth: AbsRel ``mean |d - d_gt| / d_gt`` over pixels with ``min_depth <= d_gt <= max_depth``
  (the network's range), metric (no median scaling: stereo training fixes the scale), and the
  median-scaled AbsRel (Monodepth2's monocular protocol) as a diagnostic of shape versus scale.
* Pose: RMSE of the Pose-CNN's translation error (m) and mean rotation error (deg) per frame pair.

The validation loss runs the networks in eval mode (batch-norm running statistics).  A trained
Depth-CNN on a whole sequence at its native resolution: :mod:`docvo.vo.depth_accuracy`.
"""

from __future__ import annotations

import math

import torch
from torch.utils.data import default_collate

from docvo.geometry.se3 import relative_pose_error
from docvo.metrics.depth import depth_errors
from docvo.training.dataset import FrameTriplets
from docvo.training.model import TrainingModel


@torch.no_grad()
def evaluate(model: TrainingModel, dataset: FrameTriplets, batch_size: int, device: torch.device) -> dict[str, float]:
    """Mean loss terms over ``dataset`` and, where it has ground truth, depth and pose errors."""
    was_training = model.training
    model.eval()
    c = model.config
    sums: dict[str, float] = {}
    n_batches = 0
    abs_rel = abs_rel_med = count = 0.0
    t_sq = r_deg = 0.0
    n_pose = 0
    for start in range(0, len(dataset), batch_size):
        batch = default_collate([dataset[k] for k in range(start, min(start + batch_size, len(dataset)))])
        batch = {k: v.to(device) for k, v in batch.items()}
        for k, v in model(batch).items():
            sums[k] = sums.get(k, 0.0) + float(v)
        n_batches += 1
        if batch["has_depth"].any():
            depth = model.depth_net(batch["cur"]).depth[0]
            use = batch["has_depth"]
            a, am, n = depth_errors(depth[use], batch["depth"][use], c.depth.min_depth, c.depth.max_depth)
            abs_rel, abs_rel_med, count = abs_rel + float(a), abs_rel_med + float(am), count + float(n)
        if batch["has_pose"].any():
            use = batch["has_pose"]
            T = model.pose_net(batch["prev"][use], batch["cur"][use])
            r_err, t_err = relative_pose_error(T.double(), batch["T_prev_cur"][use].double())
            t_sq += float((t_err**2).sum())
            r_deg += float(r_err.sum()) * 180 / math.pi
            n_pose += int(use.sum())
    model.train(was_training)
    out = {f"val_{k}": v / max(n_batches, 1) for k, v in sums.items()}
    if count > 0:
        out["val_abs_rel"] = abs_rel / count
        out["val_abs_rel_median_scaled"] = abs_rel_med / count
    if n_pose > 0:
        out["val_pose_t_rmse_m"] = math.sqrt(t_sq / n_pose)
        out["val_pose_r_mean_deg"] = r_deg / n_pose
    return out
