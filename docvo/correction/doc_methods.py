"""docvo's own methods on the method interface (:mod:`docvo.correction.method_interface`): DOC (pairs) and
DOC+ (triplets) for any :class:`~docvo.correction.config.DOCConfig`, Adam or second order.

Every study and sequence run reaches DOC and DOC+ through these classes, as it reaches a user's
method.  Poses are returned in float64 (``pose_exp`` of the refined pose vector, evaluated in
float64), so a chained trajectory stays rigid to float64 precision although the correction itself
runs in float32; where the correction kept its start, ``fell_back`` says so and the testbed puts
the caller's own matrix back (:func:`~docvo.correction.method_interface.keep_initial`).
"""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor

from docvo.correction.config import DOCConfig
from docvo.correction.method_interface import MethodKind, MethodResult, PairInput, TripletInput
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp


def _pose64(xi: Tensor) -> Tensor:
    """``(B, 4, 4)`` float64 ``exp(xi)``, evaluated in float64."""
    return pose_exp(xi.detach().double())


@dataclass(frozen=True)
class DOCMethod:
    """DOC (paper, section III): :func:`~docvo.correction.refine.refine_pair` with ``config``."""

    config: DOCConfig = DOCConfig()
    name: str = "doc"
    kind: MethodKind = "pair"

    def __call__(self, problem: PairInput) -> MethodResult:
        p = problem
        res = refine_pair(p.image_prev, p.image_cur, p.depth_prev, p.depth_cur, p.K, p.T_init, self.config,
                          p.explain_prev, p.explain_cur)
        return MethodResult(T=_pose64(res.xi), history=pose_exp(res.xi_history.double()),
                            loss_history=res.loss_history, loss_initial=res.loss_initial, loss=res.loss,
                            best_iteration=res.best_iteration, fell_back=res.fell_back, nonfinite=res.nonfinite)


@dataclass(frozen=True)
class DOCPlusMethod:
    """DOC+ (three frames): :func:`~docvo.correction.refine.refine_triplet` with ``config``; a
    sequence's first pair, which has no third frame, is refined by DOC (``first_pair``)."""

    config: DOCConfig = DOCConfig()
    name: str = "doc+"
    kind: MethodKind = "triplet"

    @property
    def first_pair(self) -> DOCMethod:
        return DOCMethod(self.config, name=self.name)

    def __call__(self, problem: TripletInput) -> MethodResult:
        p = problem
        res = refine_triplet(*p.images, *p.depths, p.K, p.T_pp_prev_init, p.T_prev_cur_init, self.config, *p.explains)
        return MethodResult(T=_pose64(res.xi_cur),
                            T_pp_prev=_pose64(res.xi_prev),
                            history=pose_exp(res.xi_history[..., 6:].double()),
                            loss_history=res.loss_history, loss_initial=res.loss_initial, loss=res.loss,
                            best_iteration=res.best_iteration, fell_back=res.fell_back, nonfinite=res.nonfinite)
