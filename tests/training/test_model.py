"""Contracts of docvo.training.model.TrainingModel: one module holding both networks (one DDP
wrapper), whose forward pass is the training loss as a plain dict of scalar terms, with a gradient
for both networks."""

from __future__ import annotations

from dataclasses import fields

import torch
from torch.utils.data import default_collate

from docvo.training.dataset import FrameTriplets
from docvo.training.losses import LossTerms
from docvo.training.model import TrainingModel


def test_forward_is_the_loss_terms_as_a_dict_with_gradients_for_both_networks(sequence, make_config) -> None:
    """``model(batch)`` has exactly LossTerms' fields, each a finite scalar; ``total`` reaches the
    parameters of the Depth-CNN and of the Pose-CNN."""
    config = make_config()
    torch.manual_seed(config.seed)
    model = TrainingModel(config)
    dataset = FrameTriplets([sequence], config.height, config.width)
    out = model(default_collate([dataset[0], dataset[1]]))
    assert type(out) is dict and list(out) == [f.name for f in fields(LossTerms)]
    assert all(v.shape == () and torch.isfinite(v) for v in out.values())
    out["total"].backward()
    for net in (model.depth_net, model.pose_net):
        assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.parameters())
    assert model.depth_net.config == config.depth and model.pose_net.config == config.pose
