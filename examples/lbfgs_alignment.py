"""A pose-correction method written outside docvo, as a user would write one: direct photometric
alignment of the two frames with kornia's depth warp, minimised by ``torch.optim.LBFGS``.

It implements docvo's method interface (``docvo.correction.method_interface``): a pair method gets one frame
pair with depths, ``K`` and ``B`` initial poses ``T_prev_cur``, and returns the refined poses (and,
optionally, every iterate).  Run it through the testbed with

    docvo study --preset basin --method examples/lbfgs_alignment.py:LBFGSAlignment
    pytest --docvo-method examples/lbfgs_alignment.py:LBFGSAlignment --pyargs docvo.testing.method_suite
"""

from __future__ import annotations

import torch
from kornia.geometry.conversions import axis_angle_to_rotation_matrix
from kornia.geometry.depth import warp_frame_depth

from docvo.correction.method_interface import MethodResult, PairInput


def perturbed(T0: torch.Tensor, xi: torch.Tensor) -> torch.Tensor:
    """``T0 @ [R(xi[:3]) | xi[3:]]``: a rotation vector and a translation on the right of ``T0``."""
    D = torch.eye(4, dtype=xi.dtype)
    D = torch.cat([torch.cat([axis_angle_to_rotation_matrix(xi[None, :3])[0], xi[3:, None]], 1), D[3:]], 0)
    return T0 @ D


class LBFGSAlignment:
    """Minimise the Charbonnier photometric error of the backward warp (frame ``i-1`` seen from
    frame ``i`` through frame ``i``'s depth) over a 6-vector, one hypothesis at a time, with up to
    ``iterations`` L-BFGS iterations (strong-Wolfe line search)."""

    name = "LBFGS (kornia warp)"
    kind = "pair"

    def __init__(self, iterations: int = 20, eps: float = 0.01, outside: float = 0.2) -> None:
        self.iterations, self.eps, self.outside = iterations, eps, outside

    def energy(self, p: PairInput, T: torch.Tensor) -> torch.Tensor:
        """Mean Charbonnier error over the pixels with depth; a pixel that leaves the previous image
        costs ``outside`` (a fixed denominator and this cost keep a pose from lowering the energy by
        looking away)."""
        prev, cur = p.image_prev.double(), p.image_cur.double()
        depth, K = p.depth_cur.double(), p.K.double()[None]
        warped = warp_frame_depth(torch.cat([prev, torch.ones_like(depth)], 1), depth, T[None], K)
        inside = warped[:, -1:]        # bilinear weight of in-image samples (zero padding)
        r = torch.sqrt(((warped[:, :-1] - cur * inside).abs().mean(1, keepdim=True)) ** 2 + self.eps**2)
        has_depth = depth > 0
        cost = inside * r + (1 - inside) * self.outside
        return (cost * has_depth).sum() / has_depth.sum().clamp(min=1)

    def __call__(self, p: PairInput) -> MethodResult:
        finals = []
        for T0 in p.T_init.double():
            xi = torch.zeros(6, dtype=torch.float64, requires_grad=True)
            opt = torch.optim.LBFGS([xi], lr=1.0, max_iter=self.iterations, history_size=10, line_search_fn="strong_wolfe")

            def closure() -> torch.Tensor:
                opt.zero_grad()
                loss = self.energy(p, perturbed(T0, xi))
                loss.backward()
                return loss

            opt.step(closure)   # one call runs up to `iterations` L-BFGS iterations with line searches
            finals.append(perturbed(T0, xi).detach())
        # no per-iterate history: the testbed then records the start and the result
        return MethodResult(T=torch.stack(finals).to(p.T_init.dtype))
