"""Depth-CNN: U-Net on a ResNet-style encoder, multi-scale disparity and explainability outputs.

Decoder as Monodepth2's ``DepthDecoder``: from the deepest feature upwards, each level applies a
3x3 conv + ELU, nearest 2x upsampling, concatenation with the encoder feature of that resolution
(skip connection), and a second 3x3 conv + ELU.  Decoder widths ``16, 32, 64, 128, 256`` (times
``width``) at strides ``1, 2, 4, 8, 16``.  Level ``s`` (stride ``2^s``) has two heads, both 3x3
convs on reflection-padded input with a sigmoid:

* disparity ``sigma_s`` in (0, 1), converted to depth by Monodepth2's ``disp_to_depth``:
  ``1 / depth = 1 / max_depth + (1 / min_depth - 1 / max_depth) sigma``, so depth lies in
  ``(min_depth, max_depth)`` metres (the config's range; 0.5-80 m by default for streets);
* explainability ``M_e`` in (0, 1) (SfM-Learner's mask, here predicted from the target image alone
  as the paper uses it: one mask per frame, weighting that frame's photometric errors).

Outputs are returned for scales ``0 .. num_scales - 1`` (finest first).  Depth is planar z in
metres of the input image's camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from docvo.networks.config import DepthNetConfig
from docvo.networks.resnet_encoder import ResNetEncoder, check_rgb, normalise_image

#: Monodepth2 decoder widths at strides 1, 2, 4, 8, 16 (width = 1).
DECODER_CHANNELS = (16, 32, 64, 128, 256)


@dataclass
class DepthOutput:
    """Multi-scale Depth-CNN outputs, finest scale first; scale ``s`` is ``(B, 1, H / 2^s, W / 2^s)``.

    Attributes:
        disparity: sigmoid outputs ``sigma_s`` in (0, 1).
        depth: ``disp_to_depth(sigma_s)`` in metres.
        explainability: sigmoid explainability masks in (0, 1).
    """

    disparity: list[Tensor]
    depth: list[Tensor]
    explainability: list[Tensor]


def disp_to_depth(disp: Tensor, min_depth: float, max_depth: float) -> Tensor:
    """Monodepth2's conversion of a sigmoid output ``disp`` in (0, 1) to depth in (min_depth, max_depth)."""
    min_disp, max_disp = 1.0 / max_depth, 1.0 / min_depth
    return 1.0 / (min_disp + (max_disp - min_disp) * disp)


def depth_to_disp(depth: Tensor, min_depth: float, max_depth: float) -> Tensor:
    """Inverse of :func:`disp_to_depth` (used to initialise or supervise in disparity space)."""
    min_disp, max_disp = 1.0 / max_depth, 1.0 / min_depth
    return (1.0 / depth - min_disp) / (max_disp - min_disp)


def conv_elu(in_channels: int, out_channels: int) -> nn.Sequential:
    """3x3 convolution on reflection-padded input followed by ELU (Monodepth2's ``ConvBlock``)."""
    return nn.Sequential(nn.ReflectionPad2d(1), nn.Conv2d(in_channels, out_channels, 3), nn.ELU(inplace=True))


#: Initial bias of the explainability heads: the mask starts near sigmoid(3) = 0.95 (all explainable),
#: so early training fits depth and pose instead of first raising the mask against its regulariser.
EXPLAIN_BIAS_INIT = 3.0


def head(in_channels: int, bias: float | None = None) -> nn.Sequential:
    """3x3 reflection-padded conv to one channel and a sigmoid (conv bias set to ``bias`` if given)."""
    conv = nn.Conv2d(in_channels, 1, 3)
    if bias is not None:
        nn.init.constant_(conv.bias, bias)
    return nn.Sequential(nn.ReflectionPad2d(1), conv, nn.Sigmoid())


class DepthNet(nn.Module):
    """Depth-CNN: ``image (B, 3, H, W)`` in [0, 1] -> :class:`DepthOutput`."""

    def __init__(self, config: DepthNetConfig) -> None:
        super().__init__()
        self.config = config
        self.encoder = ResNetEncoder(3, config.width, config.num_stages, config.blocks_per_stage)
        enc = self.encoder.channels  # strides 2, 4, ..., 2^(n+1)
        levels = config.num_stages + 1  # decoder levels at strides 2^n .. 1
        dec = [max(4, int(round(c * config.width))) for c in DECODER_CHANNELS[:levels]]
        self.up0 = nn.ModuleList()
        self.up1 = nn.ModuleList()
        for level in range(levels - 1, -1, -1):
            c_in = enc[-1] if level == levels - 1 else dec[level + 1]
            self.up0.append(conv_elu(c_in, dec[level]))
            skip = enc[level - 1] if level > 0 else 0
            self.up1.append(conv_elu(dec[level] + skip, dec[level]))
        self.disp_heads = nn.ModuleList(head(dec[s]) for s in range(config.num_scales))
        self.explain_heads = nn.ModuleList(head(dec[s], EXPLAIN_BIAS_INIT) for s in range(config.num_scales))

    def forward(self, image: Tensor) -> DepthOutput:
        """Multi-scale disparity, depth and explainability of ``image (B, 3, H, W)``; H, W multiples of the stride."""
        check_rgb("image", image)
        features = self.encoder(normalise_image(image))
        levels = len(features)
        x = features[-1]
        by_level: dict[int, Tensor] = {}
        for i, level in enumerate(range(levels - 1, -1, -1)):
            x = F.interpolate(self.up0[i](x), scale_factor=2.0, mode="nearest")
            if level > 0:
                x = torch.cat([x, features[level - 1]], dim=1)
            x = self.up1[i](x)
            by_level[level] = x
        c = self.config
        disp = [self.disp_heads[s](by_level[s]) for s in range(c.num_scales)]
        explain = [self.explain_heads[s](by_level[s]) for s in range(c.num_scales)]
        depth = [disp_to_depth(d, c.min_depth, c.max_depth) for d in disp]
        return DepthOutput(disparity=disp, depth=depth, explainability=explain)

    @torch.no_grad()
    def predict(self, image: Tensor) -> tuple[Tensor, Tensor]:
        """Pipeline hook: full-resolution depth and explainability of an image of any size.

        Args:
            image: ``(B, 3, H, W)`` float RGB in [0, 1], any ``H, W``.

        Returns:
            ``depth (B, 1, H, W)`` planar z in metres (in ``(min_depth, max_depth)``) and
            ``explainability (B, 1, H, W)`` in (0, 1), both of the input image's pixels.  The image is
            resized (bilinear, antialiased) to the training size ``config.height x config.width_px`` and
            the outputs are resized back (bilinear); depth is a per-pixel quantity that does not
            change with resolution, but a field of view unlike the training data degrades it.  Runs in
            eval mode and restores the previous mode.
        """
        check_rgb("image", image)
        H, W = image.shape[-2:]
        c = self.config
        was_training = self.training
        self.eval()
        x = image
        if (H, W) != (c.height, c.width_px):
            x = F.interpolate(image, size=(c.height, c.width_px), mode="bilinear", align_corners=False, antialias=True)
        out = self(x)
        self.train(was_training)
        disp, explain = out.disparity[0], out.explainability[0]
        if (H, W) != (c.height, c.width_px):
            disp = F.interpolate(disp, size=(H, W), mode="bilinear", align_corners=False)
            explain = F.interpolate(explain, size=(H, W), mode="bilinear", align_corners=False)
        return disp_to_depth(disp, c.min_depth, c.max_depth), explain
