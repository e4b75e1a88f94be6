"""docvo.correction.adam.adam is torch.optim.Adam's iteration (to round-off), records every
iterate, and flags divergence without moving the other problems."""

import numpy as np
import pytest
import torch

from docvo.correction.adam import adam


class Quartic:
    """``E(x) = sum_k c_k (x_k - 1)^4 + (x_k - 1)^2`` per problem, with an optional NaN region
    ``x_0 > nan_above``: an objective with an exact gradient, independent problems."""

    def __init__(self, P: int, nan_above: float = float("inf")) -> None:
        self.c = np.linspace(0.5, 2.0, P)
        self.nan_above = nan_above

    def _torch(self, x: torch.Tensor) -> torch.Tensor:
        d = x - 1.0
        e = (torch.as_tensor(self.c, dtype=x.dtype) * d**4 + d**2).sum(-1)
        return torch.where(x[:, 0] > self.nan_above, torch.full_like(e, float("nan")), e)

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self._torch(x)

    def value_and_grad(self, x: np.ndarray, grad: bool = True):
        xt = torch.from_numpy(x).requires_grad_(True)
        e = self._torch(xt)
        (g,) = torch.autograd.grad(e.sum(), xt)
        return e.detach().numpy(), g.numpy() if grad else None


def _torch_adam(objective, x0, rates, iterations, betas=(0.9, 0.999), eps=1e-8):
    """The reference: torch.optim.Adam, one parameter group per coordinate rate."""
    params = [x0[:, k : k + 1].clone().requires_grad_(True) for k in range(x0.shape[1])]
    opt = torch.optim.Adam([{"params": [p], "lr": float(r)} for p, r in zip(params, rates)], betas=betas, eps=eps)
    history = []
    for _ in range(iterations + 1):
        x = torch.cat([p.detach() for p in params], -1)
        history.append(x.clone())
        opt.zero_grad()
        objective._torch(torch.cat(params, -1)).sum().backward()
        opt.step()
    return torch.stack(history)


@pytest.mark.parametrize("dtype,tol", [(torch.float64, 1e-12), (torch.float32, 1e-5)])
def test_adam_equals_torch_optim_adam(dtype, tol):
    """30 steps with per-coordinate rates: every iterate equals torch.optim.Adam's to round-off, the
    energies are the objective's at those iterates, and row 0 is the start."""
    objective = Quartic(6)
    x0 = torch.linspace(-1.0, 0.5, 18, dtype=dtype).reshape(3, 6)
    rates = np.array([5e-3, 5e-3, 5e-3, 2e-2, 2e-2, 2e-2])
    losses, params, nonfinite = adam(objective, x0, rates, 30, (0.9, 0.999), 1e-8)
    reference = _torch_adam(objective, x0, rates, 30)
    assert params.dtype == dtype and params.shape == (31, 3, 6) and losses.shape == (31, 3)
    assert torch.equal(params[0], x0)
    assert (params - reference).abs().max() <= tol
    assert torch.allclose(losses, torch.stack([objective.value(p) for p in params]), rtol=tol)
    assert not nonfinite.any()


def test_divergent_problem_is_flagged_and_stops_alone():
    """A problem that enters a NaN region records inf energies from there on (its gradient is zeroed,
    so only its momentum moves it) and is flagged; the other problems follow exactly the path they
    follow alone."""
    objective = Quartic(3, nan_above=0.3)
    x0 = torch.tensor([[0.0, 0.0, 0.0], [-3.0, 0.0, 0.0]], dtype=torch.float64)
    losses, params, nonfinite = adam(objective, x0, np.full(3, 0.1), 10, (0.9, 0.999), 1e-8)
    assert nonfinite.tolist() == [True, False]
    bad = torch.isinf(losses[:, 0])
    first = int(bad.nonzero()[0])
    assert first > 0 and bad[first:].all()
    alone = adam(Quartic(3, nan_above=0.3), x0[1:], np.full(3, 0.1), 10, (0.9, 0.999), 1e-8)
    assert torch.equal(alone[1][:, 0], params[:, 1]) and torch.equal(alone[0][:, 0], losses[:, 1])


def test_nonfinite_start_is_flagged():
    """A NaN start gives inf energies throughout and never a NaN energy in the history."""
    x0 = torch.tensor([[float("nan"), 0.0], [0.0, 0.0]], dtype=torch.float32)
    losses, _, nonfinite = adam(Quartic(2), x0, np.full(2, 0.01), 3, (0.9, 0.999), 1e-8)
    assert nonfinite.tolist() == [True, False]
    assert torch.isinf(losses[:, 0]).all() and torch.isfinite(losses[:, 1]).all()
