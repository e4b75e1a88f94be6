"""Adam on the pose vectors (the paper's optimiser), one update rule for every backend.

The state is ``B x 6P`` numbers, so the iteration runs in numpy, in the parameters' dtype, on
whatever :meth:`~docvo.correction.objective.Objective.value_and_grad` returns (the fused kernels'
hand-differentiated chain or autograd): no torch graph, no optimiser object and no per-tensor
dispatch per iteration.  The rule is ``torch.optim.Adam``'s (single-tensor form, no weight decay,
no amsgrad), per coordinate ``k``-th step:

``m <- m + (g - m)(1 - b1)``, ``v <- b2 v + (1 - b2) g^2``,
``x <- x - (lr / (1 - b1^k)) m / (sqrt(v) / sqrt(1 - b2^k) + eps)``

(equal to PyTorch's to round-off: PyTorch divides ``m`` by the denominator before scaling).  Adam
acts per coordinate and each problem's energy depends on its own pose only, so a batch is exactly
``B`` separate optimisations.  Divergence: a problem whose energy, pose or gradient is not finite
gets a zero gradient (only its momentum moves it on), is flagged, and its non-finite iterates are
recorded with an infinite energy, so they are never the best.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from docvo.correction.objective import Objective


def adam(
    objective: Objective,
    x0: Tensor,
    rates: np.ndarray,
    iterations: int,
    betas: tuple[float, float],
    eps: float,
) -> tuple[Tensor, Tensor, Tensor]:
    """Run ``iterations`` Adam steps on ``objective`` from ``x0 (B, P)`` with per-coordinate rates
    ``rates (P,)``, recording every iterate.

    Returns ``loss_history (N + 1, B)`` (inf where not finite), ``param_history (N + 1, B, P)`` and
    ``nonfinite (B,)``, as tensors in ``x0``'s dtype on its device (row 0 = ``x0``).
    """
    dt = np.float32 if x0.dtype == torch.float32 else np.float64
    x = x0.detach().cpu().numpy().astype(dt)
    lr = np.asarray(rates, dtype=np.float64)
    B, P = x.shape
    b1, b2 = betas
    m = np.zeros_like(x)
    v = np.zeros_like(x)
    losses = np.empty((iterations + 1, B), dtype=dt)
    history = np.empty((iterations + 1, B, P), dtype=dt)
    nonfinite = np.zeros(B, dtype=bool)
    with np.errstate(all="ignore"):
        for it in range(iterations + 1):
            last = it == iterations
            e, g = objective.value_and_grad(x, grad=not last)
            e = e.astype(dt)
            finite = np.isfinite(e) & np.isfinite(x).all(-1)
            nonfinite |= ~finite
            losses[it] = np.where(finite, e, np.inf)
            history[it] = x
            if last:
                break
            g = np.where(finite[:, None], g, 0.0).astype(dt)
            grad_ok = np.isfinite(g).all(-1)
            nonfinite |= ~grad_ok
            g[~grad_ok] = 0
            k = it + 1
            m += (g - m) * dt(1 - b1)
            v = v * dt(b2) + dt(1 - b2) * g * g
            step = (lr / (1 - b1**k)).astype(dt)
            denom = np.sqrt(v) / dt((1 - b2**k) ** 0.5) + dt(eps)
            x = x - step * m / denom
    device = x0.device
    return torch.from_numpy(losses).to(device), torch.from_numpy(history).to(device), torch.from_numpy(nonfinite).to(device)
