"""What the optimisers minimise: a DOC/DOC+ energy of the stacked pose vectors, with its gradient.

An :class:`Objective` has two entry points, one per kind of optimiser:

* ``value(x)``: the energy ``(B,)`` at ``x (B, 6 P)`` (a tensor, no gradient): the second-order
  optimisers (:mod:`docvo.correction.gauss_newton`: step acceptance, best iterate) and the pyramid's
  start (:mod:`docvo.correction.coarse_to_fine`).
* ``value_and_grad(x, grad=True)``: energy ``(B,)`` and gradient ``(B, 6 P)`` at ``x (B, 6 P)`` as
  numpy arrays in the parameters' dtype: :func:`docvo.correction.adam.adam`, whose state is these
  small arrays.

Two implementations: :class:`AutogradObjective` (:func:`docvo.correction.energy.doc_energy` through
PyTorch autograd: every device, dtype and loss, the reference) and
:class:`docvo.correction.fused.bridge.FusedObjective` (the numba kernels: CPU, float32/float64,
L1 losses).  :func:`make_objective` picks one by ``DOCConfig.backend``.
"""

from __future__ import annotations

from typing import Protocol, Sequence

import numpy as np
import torch
from torch import Tensor

from docvo.correction.config import DOCConfig, EnergyTerms
from docvo.correction.energy import Frame, doc_energy
from docvo.correction.fused.bridge import FusedObjective
from docvo.correction.fused.warp_losses import fused_unsupported_reason
from docvo.correction.problem import Problem


class Objective(Protocol):
    """A DOC/DOC+ energy of ``B`` independent problems (see the module docstring)."""

    def value(self, x: Tensor) -> Tensor: ...

    def value_and_grad(self, x: np.ndarray, grad: bool = True) -> tuple[np.ndarray, np.ndarray | None]: ...


class AutogradObjective:
    """:func:`~docvo.correction.energy.doc_energy` of ``problem`` over ``frames`` (``B`` each) and
    ``K (B, 3, 3)``, differentiated by PyTorch autograd on the frames' device."""

    def __init__(self, problem: Problem, frames: Sequence[Frame], K: Tensor, terms: EnergyTerms) -> None:
        self.problem, self.frames, self.K, self.terms = problem, list(frames), K, terms

    def value(self, x: Tensor) -> Tensor:
        """Energy ``(B,)`` at ``x (B, 6 P)`` (no gradient)."""
        with torch.no_grad():
            return doc_energy(self.problem, x.detach(), self.frames, self.K, self.terms)

    def value_and_grad(self, x: np.ndarray, grad: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Energy ``(B,)`` and gradient ``(B, 6 P)`` at ``x (B, 6 P)``, in ``x``'s dtype.  Problems with
        a non-finite energy or pose are left out of the summed energy that is differentiated, so they
        cannot touch the other problems' gradients (theirs may be NaN: the optimiser zeroes it)."""
        xt = torch.from_numpy(x).to(self.K.device).requires_grad_(grad)
        with torch.set_grad_enabled(grad):
            e = doc_energy(self.problem, xt, self.frames, self.K, self.terms)
        if not grad:
            return e.detach().cpu().numpy(), None
        finite = torch.isfinite(e) & torch.isfinite(xt.detach()).all(-1)
        torch.where(finite, e, torch.zeros_like(e)).sum().backward()
        g = xt.grad if xt.grad is not None else torch.zeros_like(xt)  # an energy independent of x
        return e.detach().cpu().numpy(), g.cpu().numpy()


def use_fused(config: DOCConfig, image: Tensor) -> bool:
    """Whether ``config.backend`` selects the fused kernels for ``image (B, C, H, W)``'s device, dtype
    and shape (``"fused"`` where they cannot run is an error)."""
    if config.backend == "autograd":
        return False
    reason = fused_unsupported_reason(image, config.terms)
    if reason is not None and config.backend == "fused":
        raise ValueError(f"DOCConfig.backend='fused' cannot run here: {reason}; use 'auto' or 'autograd'")
    return reason is None


def make_objective(problem: Problem, frames: Sequence[Frame], K: Tensor, config: DOCConfig) -> Objective:
    """The objective of ``problem`` over prepared ``frames`` with ``K (B, 3, 3)``, on the backend that
    ``config.backend`` selects (:func:`use_fused`)."""
    if use_fused(config, frames[0].image):
        return FusedObjective(problem, frames, K, config.terms)
    return AutogradObjective(problem, frames, K, config.terms)
