"""Truncation M_std, the masked statistics and SSIM's erosion of the valid mask (docvo.correction.photometric),
checked against direct computations."""

import numpy as np
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.correction.photometric import erode_valid, masked_mean_std, truncation_mask


@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.9))
def test_truncation_keeps_exactly_errors_below_mean_plus_std(seed, invalid_fraction):
    """M_std keeps E where E < mean + std of the *valid* errors, and nothing invalid."""
    g = torch.Generator().manual_seed(seed)
    E = torch.rand(2, 1, 9, 11, generator=g, dtype=torch.float64) ** 3
    valid = torch.rand(2, 1, 9, 11, generator=g) >= invalid_fraction
    keep = truncation_mask(E, valid)
    for b in range(2):
        e, v = E[b].numpy().ravel(), valid[b].numpy().ravel()
        if v.any():
            thr = e[v].mean() + e[v].std()  # population std
            expected = v & (e < thr)
        else:
            expected = np.zeros_like(v)
        assert (keep[b].numpy().ravel() == expected).all()


@given(st.lists(st.floats(0.0, 1.0, width=32, allow_subnormal=False), min_size=2, max_size=2, unique=True), st.sampled_from([torch.float32, torch.float64]))
def test_of_two_valid_errors_the_larger_is_always_dropped(pair, dtype):
    """With two valid errors a < b, mean + std = b exactly, so M_std keeps a and drops b, whatever
    the values and dtype (the statistics are exact in float64; in float32 round-off decided)."""
    E = torch.zeros(1, 1, 3, 4, dtype=dtype)
    valid = torch.zeros(1, 1, 3, 4, dtype=torch.bool)
    E[0, 0, 0, 1], E[0, 0, 2, 3] = pair
    valid[0, 0, 0, 1] = valid[0, 0, 2, 3] = True
    keep = truncation_mask(E, valid)
    small = (0, 1) if pair[0] < pair[1] else (2, 3)
    expected = torch.zeros_like(valid)
    expected[0, 0, small[0], small[1]] = True
    assert torch.equal(keep, expected)


def test_masked_statistics_ignore_invalid_pixels():
    """Changing invalid pixels changes neither the mean nor the std."""
    E = torch.rand(1, 1, 5, 5, dtype=torch.float64)
    valid = torch.zeros(1, 1, 5, 5, dtype=torch.bool)
    valid[..., :2, :] = True
    m1, s1 = masked_mean_std(E, valid)
    E2 = E.clone()
    E2[~valid] = 1e6
    m2, s2 = masked_mean_std(E2, valid)
    assert torch.equal(m1, m2) and torch.equal(s1, s2)


def test_erode_valid_drops_pixels_next_to_invalid_ones():
    """SSIM's 3x3 windows: a pixel stays valid only if its whole neighbourhood is valid."""
    valid = torch.ones(1, 1, 6, 6, dtype=torch.bool)
    valid[0, 0, 3, 3] = False
    er = erode_valid(valid)
    assert not er[0, 0, 2:5, 2:5].any() and er.sum() == 36 - 9
