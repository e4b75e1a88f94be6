"""docvo.correction.objective: the autograd objective's value and gradient are doc_energy's, problems
with a non-finite pose are left out of the backward pass, and make_objective picks the backend
DOCConfig.backend asks for."""

import pytest
import torch

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import doc_energy, prepare_frame
from docvo.correction.fused.bridge import FusedObjective
from docvo.correction.fused.kernels import NUMBA_AVAILABLE
from docvo.correction.objective import AutogradObjective, make_objective
from docvo.correction.problem import pair_problem
from docvo.geometry.se3 import pose_exp
from docvo.synthetic.planes import default_intrinsics, render_planes, two_planes

H, W = 12, 20


def _frames(B: int, dtype=torch.float64):
    K = default_intrinsics(H, W)
    out = []
    for T in (torch.eye(4, dtype=torch.float64), pose_exp(torch.tensor([0.0, 0.01, 0.0, 0.02, 0.0, 0.2], dtype=torch.float64))):
        img, d, _ = render_planes(two_planes(seed=1), T, K, H, W)
        out.append(prepare_frame(img[None].to(dtype).expand(B, -1, -1, -1), d[None].to(dtype).expand(B, -1, -1, -1), K.to(dtype).expand(B, 3, 3)))
    return out, K.to(dtype).expand(B, 3, 3)


def test_autograd_objective_is_doc_energy_and_drops_nonfinite_problems():
    """value and value_and_grad equal doc_energy and its autograd gradient; a NaN pose does not change
    the other problem's energy or gradient."""
    frames, K = _frames(2)
    terms = EnergyTerms()
    objective = AutogradObjective(pair_problem(), frames, K, terms)
    x = torch.tensor([[0.0, 0.012, 0.0, 0.025, 0.0, 0.19], [0.0, 0.008, 0.001, 0.015, 0.0, 0.21]], dtype=torch.float64)
    xr = x.clone().requires_grad_(True)
    e_ref = doc_energy(pair_problem(), xr, frames, K, terms)
    (g_ref,) = torch.autograd.grad(e_ref.sum(), xr)
    assert torch.equal(objective.value(x), e_ref.detach())
    e, g = objective.value_and_grad(x.numpy())
    assert torch.equal(torch.from_numpy(e), e_ref.detach()) and torch.equal(torch.from_numpy(g), g_ref)
    x_nan = x.clone()
    x_nan[0, 3] = float("nan")
    e, g = objective.value_and_grad(x_nan.numpy())
    assert not torch.isfinite(torch.from_numpy(e))[0]
    assert e[1] == e_ref[1].item() and torch.equal(torch.from_numpy(g[1]), g_ref[1])
    e_only, none = objective.value_and_grad(x.numpy(), grad=False)
    assert none is None and torch.equal(torch.from_numpy(e_only), e_ref.detach())


@pytest.mark.skipif(not NUMBA_AVAILABLE, reason="numba not installed")
def test_make_objective_follows_the_backend():
    """auto and fused pick the kernels for CPU L1 losses; autograd, and auto with SSIM, pick autograd;
    fused with SSIM is an error naming the reason."""
    frames, K = _frames(1, torch.float32)
    assert isinstance(make_objective(pair_problem(), frames, K, DOCConfig()), FusedObjective)
    assert isinstance(make_objective(pair_problem(), frames, K, DOCConfig(backend="fused", loss="l1")), FusedObjective)
    assert isinstance(make_objective(pair_problem(), frames, K, DOCConfig(backend="autograd")), AutogradObjective)
    assert isinstance(make_objective(pair_problem(), frames, K, DOCConfig(loss="ssim")), AutogradObjective)
    with pytest.raises(ValueError, match="backend='fused' cannot run here: loss 'ssim'"):
        make_objective(pair_problem(), frames, K, DOCConfig(backend="fused", loss="ssim"))
