"""Deep Online Correction: refine relative poses by minimising the DOC energy with Adam (the paper)
or, with ``DOCConfig.optimizer``, Gauss-Newton / Levenberg-Marquardt (:mod:`docvo.correction.gauss_newton`).

Entry points:

* :func:`refine_pair` (DOC, paper Alg. 1): two frames, ``T_prev_cur`` refined from the forward and
  backward errors, which are linked by ``T_cur_prev = inv(T_prev_cur)``.
* :func:`refine_triplet` (DOC+): three frames ``i-2, i-1, i``; both ``T_{i-2<-i-1}`` (rate
  ``prev_lr_scale * lr``) and ``T_{i-1<-i}`` are refined.

Both take a batch of ``B`` independent problems (or ``B`` hypotheses for one image pair: images of
batch 1 broadcast against ``B`` initial poses), check and broadcast the inputs, and run one
pipeline: the structure of the energy (:mod:`docvo.correction.problem`), an objective per pyramid
level on the configured backend (:mod:`docvo.correction.objective`), the optimiser, coarse-to-fine
where ``DOCConfig.pyramid_levels > 1`` (:mod:`docvo.correction.coarse_to_fine`), and the guards
(:mod:`docvo.correction.guards`): the result keeps the best iterate by loss (never worse than the
start, by the finest level's energy), never holds a non-finite pose, and keeps the start where the
best iterate lost the overlap.  Frames and poses: ``docs/CONVENTIONS.md``.
"""

from __future__ import annotations

import functools
from typing import Sequence

import torch
from torch import Tensor

from docvo.correction.coarse_to_fine import Level, coarse_to_fine
from docvo.correction.config import DOCConfig
from docvo.correction.energy import Frame, prepare_frame
from docvo.correction.gauss_newton import linearisation
from docvo.correction.guards import Trace, refuse_lost_overlap
from docvo.correction.objective import make_objective
from docvo.correction.problem import Problem, pair_problem, triplet_problem
from docvo.correction.pyramid import build_pyramid
from docvo.correction.results import CorrectionResult, TripletResult, keep_initial_pose
from docvo.geometry.se3 import pose_exp, pose_log
from docvo.geometry.validation import (
    broadcast_batch,
    check_depth,
    check_explainability,
    check_image,
    check_intrinsics,
    check_pose,
    check_same_device_dtype,
)


def _check_config(config: object) -> None:
    if not isinstance(config, DOCConfig):
        raise TypeError(f"config: expected a DOCConfig, got {type(config).__name__}")


def _check_frames(images: Sequence[Tensor], depths: Sequence[Tensor], explains: Sequence[Tensor | None], names: Sequence[str]) -> None:
    ref = images[0]
    for img, d, m, n in zip(images, depths, explains, names):
        check_image(f"image_{n}", img)
        check_depth(f"depth_{n}", d)
        check_same_device_dtype(**{f"image_{names[0]}": ref, f"image_{n}": img, f"depth_{n}": d})
        if img.shape[1:] != ref.shape[1:]:
            raise ValueError(f"image_{n} has shape {tuple(img.shape[1:])}, image_{names[0]} has {tuple(ref.shape[1:])}")
        if d.shape[-2:] != img.shape[-2:]:
            raise ValueError(f"depth_{n} is {tuple(d.shape[-2:])} (H, W) but image_{n} is {tuple(img.shape[-2:])}")
        if m is not None:
            check_explainability(f"explain_{n}", m)
            if m.shape[-2:] != img.shape[-2:]:
                raise ValueError(f"explain_{n} is {tuple(m.shape[-2:])} (H, W) but image_{n} is {tuple(img.shape[-2:])}")


def _frames(
    images: Sequence[Tensor], depths: Sequence[Tensor], explains: Sequence[Tensor | None], K: Tensor, B: int
) -> list[Frame]:
    out = []
    for img, d, m, n in zip(images, depths, explains, range(len(images))):
        img = broadcast_batch(f"image[{n}]", img, B)
        d = broadcast_batch(f"depth[{n}]", d, B)
        m = None if m is None else broadcast_batch(f"explain[{n}]", m.to(img.dtype), B)
        out.append(prepare_frame(img, d, K, m))
    return out


def _optimise(
    problem: Problem,
    images: Sequence[Tensor],
    depths: Sequence[Tensor],
    explains: Sequence[Tensor | None],
    K: Tensor,
    x0: Tensor,
    config: DOCConfig,
) -> Trace:
    """Minimise ``problem``'s energy over checked frames (batch ``B`` or 1, the problem's frame order)
    and ``K (B, 3, 3)`` from ``x0 (B, 6 P)``, coarse-to-fine, with the overlap guard."""
    B = x0.shape[0]
    # The pyramid is built before broadcasting, so batch-1 images stay batch 1 at every level.
    pyramid = build_pyramid(tuple(images), tuple(depths), tuple(explains), K, config.pyramid_levels)

    @functools.cache  # the finest level's frames serve its objective and the overlap guard
    def level_frames(level: int) -> list[Frame]:
        lv = pyramid[level]
        return _frames(lv.images, lv.depths, lv.explains, lv.K, B)

    def make_level(level: int) -> Level:
        frames, Kl = level_frames(level), pyramid[level].K
        objective = make_objective(problem, frames, Kl, config)
        return Level(objective, linearisation(problem, frames, Kl, config, objective))

    trace = coarse_to_fine(make_level, x0, problem, config)
    return refuse_lost_overlap(trace, x0, level_frames(0), problem)


def _trace_fields(tr: Trace) -> dict[str, object]:
    """The result fields DOC and DOC+ share, read off the optimiser's trace (``fell_back``: the best
    iterate is the start)."""
    idx = torch.arange(tr.best_iteration.shape[0], device=tr.best_iteration.device)
    return dict(
        loss=tr.loss_history[tr.best_iteration, idx],
        loss_initial=tr.loss_history[0],
        loss_history=tr.loss_history,
        xi_history=tr.param_history,
        best_iteration=tr.best_iteration,
        fell_back=tr.best_iteration == 0,
        nonfinite=tr.nonfinite,
        level_loss_history=tr.level_loss_history,
        level_xi_history=tr.level_param_history,
    )


def refine_pair(
    image_prev: Tensor,
    image_cur: Tensor,
    depth_prev: Tensor,
    depth_cur: Tensor,
    K: Tensor,
    T_prev_cur: Tensor,
    config: DOCConfig = DOCConfig(),
    explain_prev: Tensor | None = None,
    explain_cur: Tensor | None = None,
) -> CorrectionResult:
    """DOC: refine ``T_prev_cur`` (points of the current frame into the previous one).

    Args:
        image_prev, image_cur: ``(B or 1, C, H, W)`` images in [0, 1].
        depth_prev, depth_cur: ``(B or 1, 1, H, W)`` planar depths in metres, 0 = invalid.
        K: ``(3, 3)`` or ``(B, 3, 3)`` intrinsics.
        T_prev_cur: ``(B, 4, 4)`` initial relative poses (e.g. from the Pose-CNN).
        config: :class:`DOCConfig`.
        explain_prev, explain_cur: optional ``(B or 1, 1, H, W)`` explainability masks in [0, 1].

    Returns:
        :class:`CorrectionResult`.
    """
    _check_config(config)
    _check_frames([image_prev, image_cur], [depth_prev, depth_cur], [explain_prev, explain_cur], ["prev", "cur"])
    T_prev_cur = check_pose("T_prev_cur", T_prev_cur)
    check_same_device_dtype(image_prev=image_prev, T_prev_cur=T_prev_cur)
    B = max(T_prev_cur.shape[0], image_prev.shape[0], image_cur.shape[0])
    T_prev_cur = broadcast_batch("T_prev_cur", T_prev_cur, B)
    K = check_intrinsics("K", K, B).to(image_prev.dtype)
    xi0 = pose_log(T_prev_cur)
    tr = _optimise(pair_problem(), (image_prev, image_cur), (depth_prev, depth_cur), (explain_prev, explain_cur), K, xi0, config)
    fields = _trace_fields(tr)
    T = keep_initial_pose(pose_exp(tr.best_params), T_prev_cur, fields["fell_back"])
    return CorrectionResult(T=T, xi=tr.best_params, **fields)


def refine_triplet(
    image_pp: Tensor,
    image_prev: Tensor,
    image_cur: Tensor,
    depth_pp: Tensor,
    depth_prev: Tensor,
    depth_cur: Tensor,
    K: Tensor,
    T_pp_prev: Tensor,
    T_prev_cur: Tensor,
    config: DOCConfig = DOCConfig(),
    explain_pp: Tensor | None = None,
    explain_prev: Tensor | None = None,
    explain_cur: Tensor | None = None,
) -> TripletResult:
    """DOC+: refine ``T_pp_prev = T_{i-2<-i-1}`` (already refined once) and ``T_prev_cur = T_{i-1<-i}``.

    Frames are ``pp = i-2``, ``prev = i-1``, ``cur = i``; arguments as in :func:`refine_pair`.  The
    energy is ``alpha (E_{i-1}^i + E_i^{i-1}) + (1 - alpha)(E_{i-2}^i + E_i^{i-2})``; the previous
    pose moves with rate ``prev_lr_scale * lr`` (second-order optimisers: an extra damping instead,
    :func:`docvo.correction.coarse_to_fine.extra_damping`).
    """
    _check_config(config)
    _check_frames(
        [image_pp, image_prev, image_cur], [depth_pp, depth_prev, depth_cur], [explain_pp, explain_prev, explain_cur], ["pp", "prev", "cur"]
    )
    T_pp_prev = check_pose("T_pp_prev", T_pp_prev)
    T_prev_cur = check_pose("T_prev_cur", T_prev_cur)
    check_same_device_dtype(image_pp=image_pp, T_pp_prev=T_pp_prev, T_prev_cur=T_prev_cur)
    B = max(T_pp_prev.shape[0], T_prev_cur.shape[0], image_pp.shape[0], image_prev.shape[0], image_cur.shape[0])
    T_pp_prev = broadcast_batch("T_pp_prev", T_pp_prev, B)
    T_prev_cur = broadcast_batch("T_prev_cur", T_prev_cur, B)
    K = check_intrinsics("K", K, B).to(image_pp.dtype)
    xp, xc = pose_log(T_pp_prev), pose_log(T_prev_cur)
    problem = triplet_problem(config.alpha, config.prev_lr_scale)
    tr = _optimise(
        problem, (image_pp, image_prev, image_cur), (depth_pp, depth_prev, depth_cur), (explain_pp, explain_prev, explain_cur),
        K, torch.cat([xp, xc], -1), config,
    )
    fields = _trace_fields(tr)
    xi_prev, xi_cur = tr.best_params[:, :6], tr.best_params[:, 6:]
    T_prev = keep_initial_pose(pose_exp(xi_prev), T_pp_prev, fields["fell_back"])
    T_cur = keep_initial_pose(pose_exp(xi_cur), T_prev_cur, fields["fell_back"])
    return TripletResult(T_prev=T_prev, T_cur=T_cur, xi_prev=xi_prev, xi_cur=xi_cur, **fields)
