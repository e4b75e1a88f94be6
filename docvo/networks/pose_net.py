"""Pose-CNN: two frames in temporal order -> the paper's 6-vector ``(r, t)`` -> ``T_prev_cur``.

As Monodepth2's separate-ResNet pose network: the frames are concatenated along channels
(``prev`` then ``cur``, 6 channels) into a :class:`ResNetEncoder`; the decoder squeezes the deepest
feature with a 1x1 conv to ``256 * width`` channels, applies two 3x3 convs (ReLU), a 1x1 conv to 6
channels, averages over space and multiplies the rotation by ``rotation_scale`` and the translation by
``translation_scale`` (both 0.01 by default: Monodepth2's output scaling, which keeps the initial
motion small).  The 6-vector is ``xi = (r, t)``: axis-angle and translation in metres,
and ``T_prev_cur = docvo.geometry.se3.pose_exp(xi)`` maps points of the current frame into the
previous one (the paper's ``T_i^{i-1}``).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from docvo.geometry.se3 import pose_exp
from docvo.networks.config import PoseNetConfig
from docvo.networks.resnet_encoder import ResNetEncoder, check_rgb, normalise_image


class PoseNet(nn.Module):
    """Pose-CNN: ``(image_prev, image_cur)`` -> ``xi (B, 6)`` via :meth:`forward_xi`, ``T_prev_cur`` via ``forward``."""

    def __init__(self, config: PoseNetConfig) -> None:
        super().__init__()
        self.config = config
        self.encoder = ResNetEncoder(6, config.width, config.num_stages, config.blocks_per_stage)
        c = max(4, int(round(256 * config.width)))
        self.decoder = nn.Sequential(
            nn.Conv2d(self.encoder.channels[-1], c, 1),
            nn.ReLU(inplace=True),
            nn.Conv2d(c, c, 3, 1, 1),
            nn.ReLU(inplace=True),
            nn.Conv2d(c, c, 3, 1, 1),
            nn.ReLU(inplace=True),
            nn.Conv2d(c, 6, 1),
        )

    def forward_xi(self, image_prev: Tensor, image_cur: Tensor) -> Tensor:
        """``xi = (r, t) (B, 6)`` of ``T_prev_cur`` from two ``(B, 3, H, W)`` images in [0, 1]."""
        check_rgb("image_prev", image_prev)
        check_rgb("image_cur", image_cur)
        x = normalise_image(torch.cat([image_prev, image_cur], dim=1))
        raw = self.decoder(self.encoder(x)[-1]).mean(dim=(2, 3))
        scale = raw.new_tensor([self.config.rotation_scale] * 3 + [self.config.translation_scale] * 3)
        return raw * scale

    def forward(self, image_prev: Tensor, image_cur: Tensor) -> Tensor:
        """``T_prev_cur (B, 4, 4)``: points of the current frame into the previous frame."""
        return pose_exp(self.forward_xi(image_prev, image_cur))

    @torch.no_grad()
    def predict(self, image_prev: Tensor, image_cur: Tensor) -> Tensor:
        """Pipeline hook: ``T_prev_cur (B, 4, 4)`` for two ``(B, 3, H, W)`` images of any (equal) size.

        Images are resized (bilinear, antialiased) to the training size; the output is a metric
        pose and needs no rescaling, but a field of view unlike the training data degrades it.
        Runs in eval mode and restores the previous mode.
        """
        check_rgb("image_prev", image_prev)
        check_rgb("image_cur", image_cur)
        if image_prev.shape != image_cur.shape:
            raise ValueError(f"image_prev {tuple(image_prev.shape)} and image_cur {tuple(image_cur.shape)} differ")
        size = (self.config.height, self.config.width_px)
        if tuple(image_prev.shape[-2:]) != size:
            image_prev, image_cur = (
                F.interpolate(x, size=size, mode="bilinear", align_corners=False, antialias=True)
                for x in (image_prev, image_cur)
            )
        was_training = self.training
        self.eval()
        T = self(image_prev, image_cur)
        self.train(was_training)
        return T
