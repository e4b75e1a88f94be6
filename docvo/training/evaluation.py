"""Validation: loss terms on held-out frames, and accuracy against ground truth where it exists.

* Depth: AbsRel ``mean |d - d_gt| / d_gt`` over pixels with ``min_depth <= d_gt <= max_depth``
  (the network's range), metric (no median scaling: stereo training fixes the scale), and the
  median-scaled AbsRel (Monodepth2's monocular protocol) as a diagnostic of shape versus scale.
* Pose: RMSE of the Pose-CNN's translation error (m) and mean rotation error (deg) per frame pair.

The validation loss runs the networks in eval mode (batch-norm running statistics).
:func:`sequence_depth_metrics` evaluates a trained Depth-CNN on a whole sequence at its native
resolution (``DepthNet.predict``), as ``python -m docvo.training.evaluation --checkpoint P --data DIR``.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import default_collate

from docvo.geometry.se3 import relative_pose_error
from docvo.networks.checkpoint import load_networks
from docvo.networks.depth_net import DepthNet
from docvo.training.dataset import FrameTriplets, SequenceLike
from docvo.training.model import TrainingModel


def depth_errors(depth: Tensor, depth_gt: Tensor, min_depth: float, max_depth: float) -> tuple[Tensor, Tensor, Tensor]:
    """Sums of ``|d - gt| / gt`` (metric, and with ``d`` scaled by ``median(gt) / median(d)`` per image)
    and the count of pixels with ``min_depth <= gt <= max_depth``; inputs ``(B, 1, H, W)``."""
    abs_rel, abs_rel_med, count = depth.new_zeros(()), depth.new_zeros(()), depth.new_zeros(())
    for d, g in zip(depth, depth_gt):
        valid = (g >= min_depth) & (g <= max_depth)
        if not valid.any():
            continue
        dv, gv = d[valid], g[valid]
        abs_rel = abs_rel + ((dv - gv).abs() / gv).sum()
        dm = dv * (gv.median() / dv.median())
        abs_rel_med = abs_rel_med + ((dm - gv).abs() / gv).sum()
        count = count + valid.sum()
    return abs_rel, abs_rel_med, count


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


@torch.no_grad()
def sequence_depth_metrics(depth_net: DepthNet, sequence: SequenceLike) -> dict[str, float]:
    """Depth AbsRel (metric and median-scaled) of ``depth_net.predict`` over every frame of ``sequence``
    with ground truth, at the sequence's native resolution, pooled over all valid pixels."""
    c = depth_net.config
    abs_rel = abs_rel_med = count = 0.0
    for i in range(len(sequence)):
        gt = sequence.depth(i)
        if gt is None:
            continue
        image = torch.from_numpy(np.ascontiguousarray(sequence.image(i), dtype=np.float32)).permute(2, 0, 1)[None]
        depth, _ = depth_net.predict(image)
        a, am, n = depth_errors(depth, torch.from_numpy(np.asarray(gt, np.float32))[None, None], c.min_depth, c.max_depth)
        abs_rel, abs_rel_med, count = abs_rel + float(a), abs_rel_med + float(am), count + float(n)
    if count == 0:
        raise ValueError("sequence has no ground-truth depth in the network's range")
    return {"abs_rel": abs_rel / count, "abs_rel_median_scaled": abs_rel_med / count, "pixels": count}


def main(argv: list[str] | None = None) -> int:
    """``python -m docvo.training.evaluation --checkpoint P --data DIR [DIR ...]``: depth metrics as JSON."""
    p = argparse.ArgumentParser(description="Depth AbsRel of a trained Depth-CNN on rendered sequences.")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--data", nargs="+", required=True, help="sequence directories (sim.io.load_sequence)")
    args = p.parse_args(argv)
    from sim.io import load_sequence

    depth_net, _ = load_networks(args.checkpoint)
    report = {str(d): sequence_depth_metrics(depth_net, load_sequence(d)) for d in args.data}
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
