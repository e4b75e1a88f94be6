"""A coarse-to-fine pyramid widens the basin on the analytic two-plane scene (3 deg + 5 cm starts).

Ray-cast scene (docvo.synthetic.planes): exact depth and brightness constancy, so the comparison
measures the optimiser and the pyramid only.  Success = the study criterion (rotation < 0.1 deg and
translation < 2 cm).  Figures are printed (``pytest -s``).

Statistical threshold: 16 trials per arm; the pyramid must converge in at least 0.5 more of them
(8 more trials).  Such a gap has a one-sided Fisher exact p-value of at most 0.006 under equal
success probabilities (0/16 vs 8/16: 0.001; 4/16 vs 12/16: 0.006), so passing is not luck; the
measured frequencies (seed 1, 48 x 160) are 0.06 -> 0.94 for Adam and 0.00 -> 0.94 for
Gauss-Newton and LM.
"""

import math

import pytest
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair
from docvo.geometry.se3 import pose_exp, relative_pose_error
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

H, W = 48, 160
TRIALS = 16
MIN_GAP = 0.5


def _problem(seed=1):
    K = default_intrinsics(H, W)
    T_gt = pose_exp(torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.5], dtype=torch.float64))
    planes = two_planes(seed=0)
    ip, dp, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
    ic, dc, _ = render_planes(planes, T_gt, K, H, W)
    g = torch.Generator().manual_seed(seed)
    r = torch.randn(TRIALS, 3, generator=g, dtype=torch.float64)
    t = torch.randn(TRIALS, 3, generator=g, dtype=torch.float64)
    delta = torch.cat([r / r.norm(dim=-1, keepdim=True) * math.radians(3.0), t / t.norm(dim=-1, keepdim=True) * 0.05], -1)
    f = lambda x: x[None].float()
    return (f(ip), f(ic), f(dp), f(dc), K.float()), (T_gt @ pose_exp(delta)).float(), T_gt.float()


PROBLEM = _problem()


def _success(cfg):
    frames, T0, T_gt = PROBLEM
    res = refine_pair(*frames, T0, cfg)
    r, t = relative_pose_error(res.T, T_gt)
    assert (res.loss <= res.loss_initial).all()
    return ((torch.rad2deg(r) < 0.1) & (t < 0.02)).float().mean().item()


@pytest.mark.parametrize("optimizer,iterations", [("adam", 20), ("gauss-newton", 10), ("levenberg-marquardt", 10)])
def test_pyramid_widens_basin_from_3_degrees(optimizer, iterations):
    """Three levels (``iterations`` per level) converge in at least MIN_GAP more of the trials than
    the single level with the same iterations at full resolution."""
    single = _success(DOCConfig(optimizer=optimizer, iterations=iterations))
    pyramid = _success(DOCConfig(optimizer=optimizer, iterations=iterations, pyramid_levels=3))
    print(f"\n{optimizer}, {iterations} it/level, 3 deg + 5 cm: success {single:.2f} (1 level) -> {pyramid:.2f} (3 levels)")
    assert pyramid >= single + MIN_GAP
