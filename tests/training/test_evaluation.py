"""Contracts of docvo.training.evaluation.evaluate: mean loss terms over the held-out frames, depth
AbsRel and pose errors where the frames have ground truth, the networks run in eval mode and the
model's mode restored."""

from __future__ import annotations

import math
from dataclasses import fields

import torch

from docvo.training.dataset import FrameTriplets
from docvo.training.evaluation import evaluate
from docvo.training.losses import LossTerms
from docvo.training.model import TrainingModel


def test_validation_reports_every_term_and_the_ground_truth_errors(val_sequence, make_config) -> None:
    """On a rendered sequence (depth and poses known): ``val_<term>`` for every loss term, the
    metric and median-scaled AbsRel and the pose errors, all finite, the errors non-negative and the
    same in batches of 1 as of 2 (pooled per pixel and per pair, batch-norm in eval mode); the
    model's training mode is restored."""
    config = make_config()
    torch.manual_seed(config.seed)
    model = TrainingModel(config)
    model.train()
    dataset = FrameTriplets([val_sequence], config.height, config.width)
    assert len(dataset) == 2
    out = evaluate(model, dataset, batch_size=2, device=torch.device("cpu"))
    assert model.training
    terms = {f"val_{f.name}" for f in fields(LossTerms)}
    extra = {"val_abs_rel", "val_abs_rel_median_scaled", "val_pose_t_rmse_m", "val_pose_r_mean_deg"}
    assert set(out) == terms | extra and all(math.isfinite(v) for v in out.values())
    assert all(out[k] >= 0 for k in extra)
    one_by_one = evaluate(model, dataset, batch_size=1, device=torch.device("cpu"))
    assert all(math.isclose(one_by_one[k], out[k], rel_tol=1e-4) for k in extra)
