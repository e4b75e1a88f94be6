"""DOC on analytic textured planes from 1 degree / 5 cm: energy and rotation error go down.

Scenes are ray-cast (docvo.synthetic.planes), so depth and brightness constancy are exact; what is
measured is the optimiser and the energy, not the renderer.  Figures are printed (``pytest -s``).
"""

import math

import torch

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair
from docvo.geometry.se3 import pose_exp, relative_pose_error
from docvo.synthetic.planes import default_intrinsics, render_planes, textured_plane, two_planes

H, W = 64, 208
TRIALS = 32


def _trials(planes, seed=0):
    K = default_intrinsics(H, W)
    T_gt = pose_exp(torch.tensor([0.0, 0.02, 0.0, 0.05, 0.0, 0.5], dtype=torch.float64))
    ip, dp, _ = render_planes(planes, torch.eye(4, dtype=torch.float64), K, H, W)
    ic, dc, _ = render_planes(planes, T_gt, K, H, W)
    g = torch.Generator().manual_seed(seed)
    r = torch.randn(TRIALS, 3, generator=g, dtype=torch.float64)
    t = torch.randn(TRIALS, 3, generator=g, dtype=torch.float64)
    delta = torch.cat([r / r.norm(dim=-1, keepdim=True) * math.radians(1.0), t / t.norm(dim=-1, keepdim=True) * 0.05], -1)
    T0 = T_gt @ pose_exp(delta)
    f = lambda x: x[None].float()
    res = refine_pair(f(ip), f(ic), f(dp), f(dc), K.float(), T0.float(), DOCConfig())
    r0, t0 = relative_pose_error(T0.float(), T_gt.float())
    r1, t1 = relative_pose_error(res.T, T_gt.float())
    return res, r0, t0, r1, t1


def _report(name, res, r0, t0, r1, t1):
    print(
        f"\n{name}: rotation {math.degrees(r0.median()):.3f} -> {math.degrees(r1.median()):.3f} deg (median), "
        f"translation {t0.median():.4f} -> {t1.median():.4f} m, rotation halved in "
        f"{int((r1 < 0.5 * r0).sum())}/{TRIALS}, energy lowered in {int((res.loss < res.loss_initial).sum())}/{TRIALS}"
    )


def test_two_planes_rotation_error_halved_in_large_majority():
    """Two planes (depth structure breaks the r_y / t_x ambiguity): default DOC from 1 deg + 5 cm
    lowers the energy in every trial and halves the rotation error in >= 90% of trials."""
    res, r0, t0, r1, t1 = _trials(two_planes(seed=0))
    _report("two planes", res, r0, t0, r1, t1)
    assert (res.loss < res.loss_initial).all()
    assert (r1 < 0.5 * r0).float().mean() >= 0.9
    assert t1.median() < t0.median()


def test_single_plane_energy_lowered_rotation_reduced():
    """One tilted plane: rotation about y and translation along x are nearly interchangeable, so 20
    Adam steps reduce the rotation error less; it still goes down in most trials and the energy in all."""
    res, r0, t0, r1, t1 = _trials(textured_plane(seed=0))
    _report("one plane", res, r0, t0, r1, t1)
    assert (res.loss < res.loss_initial).all()
    assert (r1 < r0).float().mean() >= 0.75
