"""The trained module: Depth-CNN and Pose-CNN together, with the loss as its forward pass.

One ``nn.Module`` so that a single ``DistributedDataParallel`` wraps both networks and one forward
call gives the loss whose gradients DDP averages.
"""

from __future__ import annotations

from torch import Tensor, nn

from docvo.geometry.se3 import pose_exp
from docvo.networks.depth_net import DepthNet
from docvo.networks.pose_net import PoseNet
from docvo.training.config import TrainConfig
from docvo.training.losses import LossTerms, training_loss


class TrainingModel(nn.Module):
    """``batch -> LossTerms`` for the configuration's networks and loss weights."""

    def __init__(self, config: TrainConfig) -> None:
        super().__init__()
        self.config = config
        self.depth_net = DepthNet(config.depth)
        self.pose_net = PoseNet(config.pose)

    def forward(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Loss terms of a collated :class:`~docvo.training.dataset.FrameTriplets` batch, as a dict of
        scalars (the fields of :class:`LossTerms`; a plain dict so DDP can traverse it)."""
        c = self.config
        depth_out = self.depth_net(batch["cur"])
        xi_prev_cur = self.pose_net.forward_xi(batch["prev"], batch["cur"])
        xi_cur_next = self.pose_net.forward_xi(batch["cur"], batch["next"])
        terms: LossTerms = training_loss(
            batch,
            depth_out,
            xi_prev_cur,
            xi_cur_next,
            pose_exp(xi_prev_cur),
            pose_exp(xi_cur_next),
            min_depth=c.depth.min_depth,
            max_depth=c.depth.max_depth,
            use_stereo=c.use_stereo,
            ssim_weight=c.ssim_weight,
            smooth_weight=c.smooth_weight,
            explain_reg_weight=c.explain_reg_weight,
            supervised=c.supervision == "supervised",
            depth_sup_weight=c.depth_sup_weight,
            pose_sup_weight=c.pose_sup_weight,
        )
        return dict(terms.__dict__)
