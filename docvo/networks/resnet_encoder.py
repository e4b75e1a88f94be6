"""A small ResNet-18-style image encoder (torch only), with a width multiplier and fewer stages.

Layout as torchvision's ResNet-18 (He et al. 2016) and Monodepth2's ``ResnetEncoder``: a 7x7
stride-2 stem (conv, batch norm, ReLU), a 3x3 stride-2 max-pool, then up to four stages of
``BasicBlock``s with ``64, 128, 256, 512`` channels (times ``width``), the first at stride 1, the
others at stride 2.  ``forward`` returns the stem output and every stage output, so a decoder can
use them as skip connections:

====================  ===============  =========================
feature               stride           channels (width = 1)
====================  ===============  =========================
stem (after ReLU)     2                64
stage 1               4                64
stage 2               8                128
stage 3               16               256
stage 4               32               512
====================  ===============  =========================

With ``num_stages = n`` the encoder stops after stage ``n`` and its total stride is ``2^(n + 1)``;
input heights and widths must be multiples of that stride.  No pretrained weights (the paper
starts from ImageNet; this testbed trains from scratch on rendered data).
"""

from __future__ import annotations

from torch import Tensor, nn

#: ResNet-18 stage widths at ``width = 1``.
STAGE_CHANNELS = (64, 64, 128, 256, 512)


def scaled_channels(width: float, num_stages: int) -> list[int]:
    """Channels of the stem and of the first ``num_stages`` stages for a width multiplier (>= 4 each)."""
    return [max(4, int(round(c * width))) for c in STAGE_CHANNELS[: num_stages + 1]]


class BasicBlock(nn.Module):
    """ResNet basic block: two 3x3 conv + batch norm, identity (or 1x1 projection) shortcut."""

    def __init__(self, in_channels: int, out_channels: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_channels)
        self.relu = nn.ReLU(inplace=True)
        self.shortcut: nn.Module = nn.Identity()
        if stride != 1 or in_channels != out_channels:
            self.shortcut = nn.Sequential(
                nn.Conv2d(in_channels, out_channels, 1, stride, bias=False), nn.BatchNorm2d(out_channels)
            )

    def forward(self, x: Tensor) -> Tensor:
        """``(B, C_in, H, W) -> (B, C_out, H / stride, W / stride)``."""
        y = self.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return self.relu(y + self.shortcut(x))


class ResNetEncoder(nn.Module):
    """ResNet-18-style encoder returning multi-scale features.

    Args:
        in_channels: input channels (3 for one RGB image, 6 for the Pose-CNN's frame pair).
        width: channel multiplier (1.0 is ResNet-18; 0.25 trains comfortably on a CPU).
        num_stages: number of residual stages, 1 to 4.
        blocks_per_stage: basic blocks per stage (2 in ResNet-18).
    """

    def __init__(self, in_channels: int = 3, width: float = 1.0, num_stages: int = 4, blocks_per_stage: int = 2) -> None:
        super().__init__()
        if not 1 <= num_stages <= 4:
            raise ValueError(f"num_stages must be in 1..4, got {num_stages}")
        if width <= 0 or blocks_per_stage < 1:
            raise ValueError(f"width must be > 0 and blocks_per_stage >= 1, got {width}, {blocks_per_stage}")
        ch = scaled_channels(width, num_stages)
        self.channels: list[int] = ch
        self.stride = 2 ** (num_stages + 1)
        self.stem = nn.Sequential(
            nn.Conv2d(in_channels, ch[0], 7, 2, 3, bias=False), nn.BatchNorm2d(ch[0]), nn.ReLU(inplace=True)
        )
        self.pool = nn.MaxPool2d(3, 2, 1)
        stages = []
        for s in range(1, num_stages + 1):
            blocks = [BasicBlock(ch[s - 1], ch[s], 1 if s == 1 else 2)]
            blocks += [BasicBlock(ch[s], ch[s], 1) for _ in range(blocks_per_stage - 1)]
            stages.append(nn.Sequential(*blocks))
        self.stages = nn.ModuleList(stages)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def forward(self, x: Tensor) -> list[Tensor]:
        """``x (B, C_in, H, W)`` -> features ``[stem (H/2), stage 1 (H/4), ..., stage n (H/2^(n+1))]``."""
        H, W = x.shape[-2:]
        if H % self.stride or W % self.stride:
            raise ValueError(f"input size {H}x{W} must be a multiple of the encoder stride {self.stride}")
        features = [self.stem(x)]
        y = self.pool(features[0])
        for stage in self.stages:
            y = stage(y)
            features.append(y)
        return features


def normalise_image(image: Tensor) -> Tensor:
    """Monodepth2's input normalisation of ``[0, 1]`` images: ``(x - 0.45) / 0.225``."""
    return (image - 0.45) / 0.225


def check_rgb(name: str, image: Tensor) -> None:
    """Raise unless ``image`` is a ``(B, 3, H, W)`` floating-point tensor."""
    if not isinstance(image, Tensor) or image.ndim != 4 or image.shape[1] != 3 or not image.is_floating_point():
        shape = tuple(image.shape) if isinstance(image, Tensor) else type(image).__name__
        raise ValueError(f"{name}: expected a float (B, 3, H, W) image, got {shape}")


