"""The fused path's scope check (docvo.correction.fused.warp_losses.fused_unsupported_reason): None
exactly where the kernels run (CPU, float32/float64, losses l1 and l1_truncated, 1 to 3 channels),
else a reason that names what is out of scope. The fused values and gradients equal autograd's:
tests/property/test_fused_properties.py."""

import pytest
import torch

pytest.importorskip("numba")

from docvo.correction.config import EnergyTerms  # noqa: E402
from docvo.correction.fused.warp_losses import fused_unsupported_reason  # noqa: E402


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("channels", [1, 2, 3])
@pytest.mark.parametrize("loss", ["l1", "l1_truncated"])
def test_the_kernels_run_on_cpu_float_images_of_1_to_3_channels(dtype, channels, loss):
    """Every in-scope combination has no reason against it."""
    assert fused_unsupported_reason(torch.zeros(1, channels, 2, 2, dtype=dtype), EnergyTerms(loss=loss)) is None


@pytest.mark.parametrize("image, terms, reason", [
    (torch.zeros(1, 3, 2, 2, dtype=torch.float16), EnergyTerms(), "dtype torch.float16"),
    (torch.zeros(1, 3, 2, 2), EnergyTerms(loss="ssim"), "loss 'ssim'"),
    (torch.zeros(1, 4, 2, 2), EnergyTerms(), "4 image channels"),
])
def test_out_of_scope_problems_are_named(image, terms, reason):
    """A half-precision image, the SSIM loss or a fourth channel: a reason that says which."""
    assert reason in fused_unsupported_reason(image, terms)
