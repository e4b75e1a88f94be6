"""Properties any pair method of the interface (:mod:`docvo.correction.method_interface`) should have on a
rendered problem with exact depth, each a plain function that raises ``AssertionError`` with the
measured values (pytest and hypothesis print them with the drawn example):

* :func:`check_fixed_point`: started at the true pose, it stays there (within the success
  thresholds: the energy's own minimum lies 0.006-0.051 deg and 1-11 mm from the truth on the street);
* :func:`check_energy_not_increased`: it never returns a pose with a higher DOC energy than its start
  (the paper's energy, :func:`docvo.correction.energy.doc_energy`, as the judge);
* :func:`check_rotation_halved`: a rotation-only start inside DOC's stated basin (0.25-0.5 deg on
  the street) ends with at most half its rotation error.

The packaged suite (``pytest --pyargs docvo.testing.method_suite --docvo-method SPEC``) draws the
problems with :func:`docvo.testing.rendered.rendered_pairs`.
"""

from __future__ import annotations

import numpy as np
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.energy import doc_energy, prepare_frame
from docvo.correction.method_interface import PairInput, PoseCorrectionMethod, call_method
from docvo.correction.problem import pair_problem
from docvo.geometry.se3 import pose_log, relative_pose_error
from docvo.testing.rendered import RenderedPair

#: The study's success thresholds (:class:`docvo.study.success.SuccessCriterion`).
FIXED_POINT_ROT_DEG, FIXED_POINT_TRANS_M = 0.1, 0.02
#: Relative slack of the energy comparison (float32 energies of nearly equal poses).
ENERGY_SLACK = 1e-5


def corrected(method: PoseCorrectionMethod, x: PairInput) -> torch.Tensor:
    """The method's ``(B, 4, 4)`` result for ``x``, checked (the method cannot change ``x``, which the
    properties then score it on): a non-finite or non-rigid pose fails."""
    result, ok = call_method(method, x)
    assert bool(ok.all()), f"method {method.name!r} returned a non-finite or non-rigid pose: {result.T}"
    return result.T.detach()


def pair_energy(x: PairInput, T: torch.Tensor, config: DOCConfig = DOCConfig()) -> torch.Tensor:
    """The DOC energy ``(B,)`` of poses ``T (B, 4, 4)`` on the pair of ``x``."""
    B = T.shape[0]
    K = x.K.to(torch.float32).expand(B, 3, 3)
    frames = [prepare_frame(x.image_prev, x.depth_prev, K, x.explain_prev if config.explainability_mask else None),
              prepare_frame(x.image_cur, x.depth_cur, K, x.explain_cur if config.explainability_mask else None)]
    with torch.no_grad():
        return doc_energy(pair_problem(), pose_log(T.double()).float(), frames, K, config.terms)


def _errors(T: torch.Tensor, T_gt: torch.Tensor) -> tuple[float, float]:
    r, t = relative_pose_error(T.double(), T_gt.double().expand_as(T.double()))
    return float(np.degrees(r.max().item())), float(t.max().item())


def check_fixed_point(method: PoseCorrectionMethod, pair: RenderedPair) -> None:
    """Started at the truth, the result is within 0.1 deg and 2 cm of it."""
    T_gt = pair.problem.T_gt[None]
    rot, trans = _errors(corrected(method, pair.input(T_gt.float())), T_gt)
    assert rot < FIXED_POINT_ROT_DEG and trans < FIXED_POINT_TRANS_M, (
        f"{method.name!r} started at the truth moved {rot:.3f} deg and {100 * trans:.2f} cm "
        f"(allowed: {FIXED_POINT_ROT_DEG} deg, {100 * FIXED_POINT_TRANS_M:g} cm)")


def check_energy_not_increased(method: PoseCorrectionMethod, pair: RenderedPair, config: DOCConfig = DOCConfig()) -> None:
    """The DOC energy of the result is not above that of the start."""
    x = pair.input()
    e0, e1 = pair_energy(x, x.T_init, config), pair_energy(x, corrected(method, x), config)
    assert bool((e1 <= e0 * (1 + ENERGY_SLACK)).all()), f"{method.name!r} raised the DOC energy from {e0.tolist()} to {e1.tolist()}"


def check_rotation_halved(method: PoseCorrectionMethod, pair: RenderedPair) -> None:
    """A rotation-only start ends with at most half its rotation error."""
    x = pair.input()
    before = pair.rotation_deg
    after, _ = _errors(corrected(method, x), pair.problem.T_gt[None])
    assert after <= 0.5 * before, f"{method.name!r} reduced a {before:.3f} deg rotation error only to {after:.3f} deg"
