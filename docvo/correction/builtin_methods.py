"""docvo's own methods on the method interface (:mod:`docvo.correction.method`): DOC (pairs) and
DOC+ (triplets) for any :class:`~docvo.correction.config.DOCConfig`, Adam or second order."""

from __future__ import annotations

from dataclasses import dataclass

from docvo.correction.config import DOCConfig
from docvo.correction.method import MethodKind, MethodResult, PairInput, TripletInput
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp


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
        # float64 iterates: the errors of an iterate are measured in float64 (as before the interface)
        return MethodResult(T=res.T, history=pose_exp(res.xi_history.double()), loss_history=res.loss_history,
                            best_iteration=res.best_iteration, fell_back=res.fell_back, nonfinite=res.nonfinite)


@dataclass(frozen=True)
class DOCPlusMethod:
    """DOC+ (three frames): :func:`~docvo.correction.refine.refine_triplet` with ``config``."""

    config: DOCConfig = DOCConfig()
    name: str = "doc+"
    kind: MethodKind = "triplet"

    def __call__(self, problem: TripletInput) -> MethodResult:
        p = problem
        res = refine_triplet(*p.images, *p.depths, p.K, p.T_pp_prev_init, p.T_prev_cur_init, self.config, *p.explains)
        return MethodResult(T=res.T_cur, T_pp_prev=res.T_prev, history=pose_exp(res.xi_history[..., 6:].double()),
                            loss_history=res.loss_history, best_iteration=res.best_iteration, fell_back=res.fell_back,
                            nonfinite=res.nonfinite)
