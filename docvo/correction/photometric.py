"""Photometric error maps and their reduction over valid pixels.

All maps are ``(B, 1, H, W)``; ``valid`` masks are ``(B, 1, H, W)`` bool.  Invalid pixels never enter
a statistic or a mean.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


def l1_error(a: Tensor, b: Tensor) -> Tensor:
    """Per-pixel L1 error over channels, ``(B, C, H, W) x2 -> (B, 1, H, W)``.

    The paper's ``||I - I'||_1``, divided by ``C`` so that errors of images in [0, 1] stay in [0, 1]
    (a constant factor changes neither the truncation nor Adam's steps).
    """
    return (a - b).abs().mean(dim=1, keepdim=True)


def masked_mean_std(error: Tensor, valid: Tensor) -> tuple[Tensor, Tensor]:
    """Mean and (population) standard deviation of ``error`` over ``valid`` pixels, per image: ``(B,)``."""
    w = valid.to(error.dtype)
    n = w.flatten(1).sum(1).clamp_min(1)
    mean = (error * w).flatten(1).sum(1) / n
    var = (((error - mean[:, None, None, None]) ** 2) * w).flatten(1).sum(1) / n
    return mean, var.sqrt()


def truncation_mask(error: Tensor, valid: Tensor) -> Tensor:
    """The paper's outlier rejecter as a mask: ``valid & (E < mean(E) + std(E))``.

    ``M_std(E) = E * truncation_mask(E, valid)``.  Statistics are over valid pixels of each image and
    are not differentiated (the threshold is a constant for the gradient).

    They are computed in float64 whatever ``error``'s dtype: with exactly two valid errors
    ``a < b``, ``mean + std`` is ``b`` itself, and only exact arithmetic (which float64 is on float32
    errors: the sums, squares and root are exact) excludes ``b`` every time; in float32 round-off
    decided, so poses a round-off apart could have energies ``b / 2`` apart.
    """
    with torch.no_grad():
        e64 = error.detach().to(torch.float64)
        mean, std = masked_mean_std(e64, valid)
        threshold = (mean + std)[:, None, None, None]
        return valid & (e64 < threshold)


def ssim_error(a: Tensor, b: Tensor) -> Tensor:
    """Structural dissimilarity ``(1 - SSIM) / 2`` with 3x3 windows, ``(B, C, H, W) x2 -> (B, 1, H, W)``.

    As Monodepth2's ``SSIM`` layer: 3x3 average pooling on reflection-padded images, constants
    ``C1 = 0.01^2``, ``C2 = 0.03^2``, clamped to [0, 1], then averaged over channels.
    """
    C1, C2 = 0.01**2, 0.03**2
    a_p = F.pad(a, (1, 1, 1, 1), mode="reflect")
    b_p = F.pad(b, (1, 1, 1, 1), mode="reflect")
    mu_a = F.avg_pool2d(a_p, 3, 1)
    mu_b = F.avg_pool2d(b_p, 3, 1)
    sigma_a = F.avg_pool2d(a_p * a_p, 3, 1) - mu_a**2
    sigma_b = F.avg_pool2d(b_p * b_p, 3, 1) - mu_b**2
    sigma_ab = F.avg_pool2d(a_p * b_p, 3, 1) - mu_a * mu_b
    num = (2 * mu_a * mu_b + C1) * (2 * sigma_ab + C2)
    den = (mu_a**2 + mu_b**2 + C1) * (sigma_a + sigma_b + C2)
    return ((1 - num / den) / 2).clamp(0, 1).mean(dim=1, keepdim=True)


def erode_valid(valid: Tensor) -> Tensor:
    """Pixels whose whole 3x3 neighbourhood is valid (for window-based errors such as SSIM)."""
    inv = (~valid).to(torch.float32)
    return F.max_pool2d(inv, 3, stride=1, padding=1) == 0


def ssim_l1_error(a: Tensor, b: Tensor, ssim_weight: float = 0.85) -> Tensor:
    """Monodepth2's photometric error ``w (1 - SSIM)/2 + (1 - w) L1`` with ``w = 0.85``."""
    return ssim_weight * ssim_error(a, b) + (1 - ssim_weight) * l1_error(a, b)


def masked_mean(error: Tensor, weight: Tensor, valid: Tensor) -> Tensor:
    """``sum(weight * error) / count(valid)`` per image, ``(B,)``; 0 where no pixel is valid.

    ``weight`` carries the masks (occlusion, explainability, truncation) and is 0 off ``valid``;
    the denominator counts valid pixels so that masked-out pixels contribute 0, as in the paper's
    ``M * E_pho``.
    """
    n = valid.flatten(1).sum(1).clamp_min(1).to(error.dtype)
    return (error * weight).flatten(1).sum(1) / n
