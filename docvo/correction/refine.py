"""Deep Online Correction: refine relative poses by minimising the DOC energy with Adam (the paper)
or, with ``DOCConfig.optimizer``, Gauss-Newton / Levenberg-Marquardt (:mod:`docvo.correction.gauss_newton`).

Entry points:

* :func:`refine_pair` (DOC, paper Alg. 1): two frames, ``T_prev_cur`` refined from the forward and
  backward errors, which are linked by ``T_cur_prev = inv(T_prev_cur)``.
* :func:`refine_triplet` (DOC+): three frames ``i-2, i-1, i``; both ``T_{i-2<-i-1}`` (rate
  ``prev_lr_scale * lr``) and ``T_{i-1<-i}`` are refined.

Both take a batch of ``B`` independent problems (or ``B`` hypotheses for one image pair: images of
batch 1 broadcast against ``B`` initial poses).  Adam acts per coordinate and each problem's loss
only depends on its own pose, so a batch is exactly ``B`` separate optimisations.  The result keeps
the best iterate by loss (never worse than the start) and never holds a non-finite pose.

``DOCConfig.pyramid_levels > 1`` runs any optimiser coarse-to-fine on an image pyramid
(:mod:`docvo.correction.pyramid`); the guarantees then hold for the finest level's energy.
"""

from __future__ import annotations

import numbers

from dataclasses import asdict, dataclass, replace
from functools import partial
from typing import Callable, Literal, Sequence

import torch
from torch import Tensor

from docvo.correction.energy import LOSSES, EnergyTerms, Frame, LossName, pair_energy, prepare_frame, triplet_energy
from docvo.correction.fused.energy import NUMBA_AVAILABLE, FusedProblem, fused_adam, fused_pair_energy_grad, fused_triplet_energy_grad, fused_unsupported_reason, fused_valid_counts
from docvo.correction.gauss_newton import IRLS_EPS, damped_iterations, normal_equations, pair_poses, triplet_poses
from docvo.geometry.se3 import pose_exp, pose_log
from docvo.correction.masks import OcclusionForm
from docvo.correction.pyramid import build_pyramid
from docvo.geometry.warp import project_to_source
from docvo.geometry.validation import (
    broadcast_batch,
    check_depth,
    check_image,
    check_intrinsics,
    check_pose,
    check_same_device_dtype,
    check_tensor,
)

#: Default Adam rate (per coordinate: radians and metres share it, as in the paper, which does not
#: give its value).  Chosen by the learning-rate study, ``docvo study --preset lr --pairs 2 3 5 6
#: --trials 16`` (street, 208x64, 704 trials per rate, rates 1e-4 ... 5e-2): 5e-3 has both the widest
#: basin (30.0% of the table converges; 2e-3: 28.6%, 1e-2: 19.3%) and the lowest median final
#: rotation error (0.129 deg), so it wins under the rule "widest basin among rates within 50% of the
#: best final error".  A separate, larger translation rate (``lr_translation``) widens the
#: translation basin further (see the basin study in the README).
DEFAULT_LR = 5e-3

Backend = Literal["auto", "fused", "autograd"]
BACKENDS: tuple[str, ...] = ("auto", "fused", "autograd")
Optimizer = Literal["adam", "gauss-newton", "levenberg-marquardt"]
OPTIMIZERS: tuple[str, ...] = ("adam", "gauss-newton", "levenberg-marquardt")
Robust = Literal["truncation", "huber"]
ROBUST: tuple[str, ...] = ("truncation", "huber")


@dataclass(frozen=True)
class DOCConfig:
    """Settings of the online correction; defaults are the paper's where it gives them.

    Attributes:
        iterations: optimiser steps ``N`` (paper: 20 Adam steps; GN/LM: linearisations).
        lr: Adam learning rate of the current pose (not given by the paper; chosen by the
            learning-rate study, see ``DEFAULT_LR``).
        lr_translation: separate rate for the translation coordinates; ``None`` = ``lr`` (paper).
        prev_lr_scale: DOC+ rate of the previous pose relative to ``lr`` (paper: 10x smaller); GN/LM
            damp the previous pose by an extra ``(1 / prev_lr_scale - 1) diag(H)`` instead.
        alpha: DOC+ weight of the consecutive pair (paper: 0.8).
        loss: ``"l1_truncated"`` (paper's ``M_std`` of L1), ``"l1"``, or ``"ssim"`` (Monodepth2's
            0.85 SSIM + 0.15 L1, 3x3 windows).
        occlusion_mask: use ``M_o`` (paper: yes).
        occlusion_form: ``"compensated"`` (default: the printed form flags visible points in the
            backward warp under forward motion, see :mod:`docvo.correction.masks`) or ``"printed"``.
        explainability_mask: use ``M_e`` when one is given (paper: yes).
        d_max: ``d_m`` of the occlusion mask in metres (paper: 5); ``inf`` disables it.
        occlusion_tol: relative depth tolerance of the occlusion test (both forms).
        betas, eps: Adam's (PyTorch defaults).
        backend: how the energy and its gradient are evaluated, with the same value and gradient
            (to round-off): ``"fused"`` (:mod:`docvo.correction.fused.energy`: one numba kernel per pass, CPU,
            float32/float64, losses ``"l1"``/``"l1_truncated"``; an error where it cannot run),
            ``"autograd"`` (:mod:`docvo.correction.energy` through PyTorch autograd: every device, dtype and
            loss, the reference), or ``"auto"`` (fused where it can run, else autograd).
            Gauss-Newton/LM use the backend for the energy (acceptance and best iterate); their
            normal equations come from :mod:`docvo.correction.gauss_newton`, assembled by the numba kernel of
            :mod:`docvo.correction.fused.normal_equations` except with ``"autograd"`` (eager PyTorch throughout).
        optimizer: ``"adam"`` (the paper), ``"gauss-newton"`` (IRLS Gauss-Newton step on the same
            energy, :mod:`docvo.correction.gauss_newton`) or ``"levenberg-marquardt"`` (the same step with
            Marquardt damping ``H + lambda diag(H)``, accepted only where the DOC energy decreases).
            Second-order optimisers support the losses ``"l1_truncated"`` and ``"l1"``.
        lm_lambda0: initial LM damping ``lambda``.
        lm_up: factor on ``lambda`` after a rejected LM step (> 1).
        lm_down: factor on ``lambda`` after an accepted LM step (in (0, 1)).
        robust: IRLS weights of the second-order optimisers on the per-channel residuals ``e``:
            ``"truncation"`` = the energy's own L1 (``1 / max(|e|, IRLS_EPS)``, masks and truncation as in
            the energy), ``"huber"`` = Huber weights ``1 / max(|e|, huber_delta)`` on top of the same
            masks.  Adam ignores it.
        huber_delta: Huber threshold on a channel residual (image units in [0, 1]).
        pyramid_levels: coarse-to-fine levels (:mod:`docvo.correction.pyramid`), for every optimiser; 1 (default)
            = the input resolution only, exactly the single-level optimisation.  Level ``l`` has
            images, explainability and intrinsics at ``1/2^l`` (2x2 block means, half-pixel rule)
            and depth by the harmonic mean of one-surface 2x2 blocks (mixed blocks invalid).  The
            optimiser runs coarsest first; each level starts from the previous level's best iterate
            (by that level's energy), and the returned pose is the best, by the *finest* level's
            energy, of the initial pose and the finest level's iterates.
        pyramid_iterations: iterations per level, coarsest first (length ``pyramid_levels``); None =
            ``iterations`` at every level, which costs about ``4/3`` of one level's time (a level has
            a quarter of the pixels of the next).  The finest entry is what ``iterations`` is for one
            level.
    """

    iterations: int = 20
    lr: float = DEFAULT_LR
    lr_translation: float | None = None
    prev_lr_scale: float = 0.1
    alpha: float = 0.8
    loss: LossName = "l1_truncated"
    occlusion_mask: bool = True
    occlusion_form: OcclusionForm = "compensated"
    explainability_mask: bool = True
    d_max: float = 5.0
    occlusion_tol: float = 0.02
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8
    backend: Backend = "auto"
    optimizer: Optimizer = "adam"
    lm_lambda0: float = 1e-3
    lm_up: float = 10.0
    lm_down: float = 0.1
    robust: Robust = "truncation"
    huber_delta: float = 0.02
    pyramid_levels: int = 1
    pyramid_iterations: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if isinstance(self.iterations, bool) or not isinstance(self.iterations, numbers.Integral):
            raise TypeError(f"DOCConfig.iterations must be an integer, got {self.iterations!r}")
        object.__setattr__(self, "iterations", int(self.iterations))  # numpy integers become int
        if self.iterations < 0:
            raise ValueError(f"DOCConfig.iterations must be >= 0, got {self.iterations}")
        for name in ("lr", "prev_lr_scale"):
            v = getattr(self, name)
            if not (v > 0 and v < float("inf")):
                raise ValueError(f"DOCConfig.{name} must be a positive finite number, got {v}")
        if not self.d_max > 0:  # inf is allowed: no d_m, every pixel goes through the depth test
            raise ValueError(f"DOCConfig.d_max must be positive (inf disables d_m), got {self.d_max}")
        if self.lr_translation is not None and not (0 < self.lr_translation < float("inf")):
            raise ValueError(f"DOCConfig.lr_translation must be positive or None, got {self.lr_translation}")
        if not 0 <= self.alpha <= 1:
            raise ValueError(f"DOCConfig.alpha must be in [0, 1], got {self.alpha}")
        if self.loss not in LOSSES:
            raise ValueError(f"DOCConfig.loss must be one of {LOSSES}, got {self.loss!r}")
        if self.occlusion_form not in ("printed", "compensated"):
            raise ValueError(f"DOCConfig.occlusion_form must be 'printed' or 'compensated', got {self.occlusion_form!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"DOCConfig.backend must be one of {BACKENDS}, got {self.backend!r}")
        if self.optimizer not in OPTIMIZERS:
            raise ValueError(f"DOCConfig.optimizer must be one of {OPTIMIZERS}, got {self.optimizer!r}")
        if self.optimizer != "adam" and self.loss == "ssim":
            raise ValueError(f"DOCConfig.loss 'ssim' is not supported by optimizer {self.optimizer!r}; use 'l1_truncated' or 'l1'")
        if not 0 <= self.lm_lambda0 < float("inf"):
            raise ValueError(f"DOCConfig.lm_lambda0 must be a finite number >= 0, got {self.lm_lambda0}")
        if not 1 < self.lm_up < float("inf"):
            raise ValueError(f"DOCConfig.lm_up must be a finite number > 1, got {self.lm_up}")
        if not 0 < self.lm_down < 1:
            raise ValueError(f"DOCConfig.lm_down must be in (0, 1), got {self.lm_down}")
        if self.robust not in ROBUST:
            raise ValueError(f"DOCConfig.robust must be one of {ROBUST}, got {self.robust!r}")
        if not 0 < self.huber_delta < float("inf"):
            raise ValueError(f"DOCConfig.huber_delta must be a positive finite number, got {self.huber_delta}")
        if isinstance(self.pyramid_levels, bool) or not isinstance(self.pyramid_levels, int) or self.pyramid_levels < 1:
            raise ValueError(f"DOCConfig.pyramid_levels must be an integer >= 1, got {self.pyramid_levels!r}")
        if self.pyramid_iterations is not None:
            its = tuple(self.pyramid_iterations)
            if len(its) != self.pyramid_levels or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in its):
                raise ValueError(
                    f"DOCConfig.pyramid_iterations must be None or {self.pyramid_levels} integer(s) >= 0 "
                    f"(one per level, coarsest first), got {self.pyramid_iterations!r}"
                )
            object.__setattr__(self, "pyramid_iterations", its)  # a list from JSON becomes a tuple

    @property
    def level_iterations(self) -> tuple[int, ...]:
        """Iterations of each pyramid level, coarsest first (``(iterations,)`` for one level)."""
        if self.pyramid_iterations is None:
            return (self.iterations,) * self.pyramid_levels
        return self.pyramid_iterations

    @property
    def terms(self) -> EnergyTerms:
        return EnergyTerms(
            loss=self.loss,
            occlusion=self.occlusion_mask,
            occlusion_form=self.occlusion_form,
            explainability=self.explainability_mask,
            d_max=self.d_max,
            occlusion_tol=self.occlusion_tol,
        )

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class CorrectionResult:
    """Outcome of :func:`refine_pair` for ``B`` problems (``N`` = iterations).

    Attributes:
        T: ``(B, 4, 4)`` refined ``T_prev_cur`` (the best iterate by loss).
        xi: ``(B, 6)`` its pose vector ``(r, t)``.
        loss: ``(B,)`` energy at ``T``; ``<= loss_initial`` whenever that is finite.
        loss_initial: ``(B,)`` energy at the initial pose.
        loss_history: ``(N + 1, B)`` energy of every iterate (iterate 0 = initial pose), inf where
            non-finite.
        xi_history: ``(N + 1, B, 6)`` every iterate's pose vector.
        best_iteration: ``(B,)`` index of the returned iterate.
        fell_back: ``(B,)`` True where the initial pose is returned (no iterate improved on it, or
            its energy was not finite).
        nonfinite: ``(B,)`` True where some iterate had a non-finite energy or gradient (divergence).
        level_loss_history, level_xi_history: with a pyramid (``DOCConfig.pyramid_levels = L > 1``),
            the coarse levels' own histories, coarsest first: ``(N_l + 1, B)`` energies *at level l*
            and ``(N_l + 1, B, 6)`` poses (row 0 = the level's start); empty for one level.

    With a pyramid, ``loss_history``/``xi_history`` are ``(N_0 + 2, ...)``: row 0 = the initial pose,
    then the finest level's run (row 1 = the pose handed down by the coarse levels), all energies on
    the finest level; ``best_iteration`` indexes these rows.
    """

    T: Tensor
    xi: Tensor
    loss: Tensor
    loss_initial: Tensor
    loss_history: Tensor
    xi_history: Tensor
    best_iteration: Tensor
    fell_back: Tensor
    nonfinite: Tensor
    level_loss_history: tuple[Tensor, ...] = ()
    level_xi_history: tuple[Tensor, ...] = ()


@dataclass
class TripletResult:
    """Outcome of :func:`refine_triplet`; as :class:`CorrectionResult`, for both poses.

    ``T_prev`` is the re-refined ``T_{i-2<-i-1}``, ``T_cur`` the refined ``T_{i-1<-i}``;
    ``xi_history`` is ``(N + 1, B, 12)`` = (previous, current) pose vectors (pyramid rows as there).
    """

    T_prev: Tensor
    T_cur: Tensor
    xi_prev: Tensor
    xi_cur: Tensor
    loss: Tensor
    loss_initial: Tensor
    loss_history: Tensor
    xi_history: Tensor
    best_iteration: Tensor
    fell_back: Tensor
    nonfinite: Tensor
    level_loss_history: tuple[Tensor, ...] = ()
    level_xi_history: tuple[Tensor, ...] = ()


@dataclass
class _Trace:
    loss_history: Tensor
    param_history: Tensor
    best_iteration: Tensor
    best_params: Tensor
    nonfinite: Tensor
    level_loss_history: tuple[Tensor, ...] = ()
    level_param_history: tuple[Tensor, ...] = ()


def _adam_best_iterate(
    energy: Callable[[Sequence[Tensor]], Tensor],
    init: Sequence[Tensor],
    lrs: Sequence[float],
    config: DOCConfig,
) -> _Trace:
    """Minimise a batched energy ``(B,)`` over parameter blocks ``init[k] (B, 3)`` with Adam.

    Records every iterate, keeps the best by loss, and zeroes the gradient of any problem whose
    energy or gradient is not finite (its pose then stays where it was).

    An energy of the fused backend carries ``fused_energy_grad`` (numpy energy and analytic gradient,
    :mod:`docvo.correction.fused.energy`): the same Adam then runs in numpy, without a torch graph per iteration.
    """
    fast = getattr(energy, "fused_energy_grad", None)
    if fast is not None:
        return _best_trace(*fused_adam(fast, init, lrs, config.iterations, config.betas, config.eps))
    params = [p.detach().clone().requires_grad_(True) for p in init]
    opt = torch.optim.Adam(
        [{"params": [p], "lr": lr} for p, lr in zip(params, lrs)], betas=config.betas, eps=config.eps
    )
    N = config.iterations
    B = params[0].shape[0]
    losses = []
    history = []
    nonfinite = torch.zeros(B, dtype=torch.bool, device=params[0].device)
    for it in range(N + 1):
        last = it == N
        with torch.set_grad_enabled(not last):
            e = energy(params)
        finite = torch.isfinite(e)
        flat = torch.cat([p.detach() for p in params], dim=-1)
        finite &= torch.isfinite(flat).all(-1)
        nonfinite |= ~finite
        losses.append(torch.where(finite, e.detach(), torch.full_like(e.detach(), float("inf"))))
        history.append(flat.clone())
        if last:
            break
        opt.zero_grad(set_to_none=False)
        torch.where(finite, e, torch.zeros_like(e)).sum().backward()
        with torch.no_grad():
            for p in params:
                if p.grad is None:  # a block the energy does not depend on
                    p.grad = torch.zeros_like(p)
            grad_ok = torch.stack([torch.isfinite(p.grad).all(-1) for p in params]).all(0)
            nonfinite |= ~grad_ok
            for p in params:
                p.grad[~grad_ok] = 0
        opt.step()
    return _best_trace(torch.stack(losses), torch.stack(history), nonfinite)


def _best_trace(loss_history: Tensor, param_history: Tensor, nonfinite: Tensor) -> _Trace:
    """Keep the best iterate of ``loss_history (N + 1, B)`` / ``param_history (N + 1, B, P)``."""
    # Earliest best (argmin returns the first minimum): ties keep the initial pose.
    best = loss_history.argmin(0)
    best_params = param_history[best, torch.arange(best.shape[0], device=best.device)]
    return _Trace(loss_history, param_history, best, best_params, nonfinite)


def _minimise(
    energy: Callable[[Sequence[Tensor]], Tensor],
    init: Sequence[Tensor],
    lrs: Sequence[float],
    config: DOCConfig,
    linearise: Callable[[Tensor], tuple[Tensor, Tensor]],
    extra_damping: Tensor,
) -> _Trace:
    """Run ``config.optimizer`` on ``energy`` from the parameter blocks ``init`` (Adam: rates ``lrs``;
    Gauss-Newton/LM: normal equations ``linearise(x)`` of the concatenated blocks ``x (B, P)`` and a
    fixed extra damping ``extra_damping (P,)``, see :func:`docvo.correction.gauss_newton.damped_iterations`)."""
    if config.optimizer == "adam":
        return _adam_best_iterate(energy, init, lrs, config)
    sizes = [p.shape[-1] for p in init]

    def flat_energy(x: Tensor) -> Tensor:
        return energy(list(torch.split(x, sizes, dim=-1)))

    histories = damped_iterations(
        flat_energy,
        linearise,
        torch.cat(list(init), dim=-1),
        config.iterations,
        marquardt=config.optimizer == "levenberg-marquardt",
        lambda0=config.lm_lambda0,
        up=config.lm_up,
        down=config.lm_down,
        extra_damping=extra_damping,
    )
    return _best_trace(*histories)


#: What one pyramid level gives the optimiser: the energy of parameter blocks (``(B,)``) and the
#: normal equations of the concatenated blocks (second-order optimisers).
LevelProblem = tuple[Callable[[Sequence[Tensor]], Tensor], Callable[[Tensor], tuple[Tensor, Tensor]]]


def _coarse_to_fine(
    make_level: Callable[[int], LevelProblem],
    levels: int,
    init: Sequence[Tensor],
    lrs: Sequence[float],
    config: DOCConfig,
    extra_damping: Tensor,
) -> _Trace:
    """Run ``config.optimizer`` on pyramid levels ``levels - 1`` (coarsest) down to 0 (finest).

    ``make_level(l)`` builds level ``l``'s problem.  Each level starts from the previous level's
    best iterate by that level's energy.  The returned trace is on level 0: row 0 = ``init``, then
    level 0's own history (its row 0 = the hand-off), so the best iterate is chosen by the finest
    energy among the initial pose and the finest iterates, and a pyramid is never worse at full
    resolution than its start.  One level is exactly :func:`_minimise`.
    """
    its = config.level_iterations
    if levels == 1:
        energy, linearise = make_level(0)
        cfg = config if its[-1] == config.iterations else replace(config, iterations=its[-1])
        return _minimise(energy, init, lrs, cfg, linearise, extra_damping)
    sizes = [p.shape[-1] for p in init]
    x: Sequence[Tensor] = list(init)
    nonfinite = torch.zeros(init[0].shape[0], dtype=torch.bool, device=init[0].device)
    coarse_losses, coarse_params = [], []
    for level, n in zip(range(levels - 1, 0, -1), its[:-1]):
        energy, linearise = make_level(level)
        tr = _minimise(energy, x, lrs, replace(config, iterations=n), linearise, extra_damping)
        nonfinite |= tr.nonfinite
        coarse_losses.append(tr.loss_history)
        coarse_params.append(tr.param_history)
        x = list(torch.split(tr.best_params, sizes, dim=-1))
    energy, linearise = make_level(0)
    tr = _minimise(energy, x, lrs, replace(config, iterations=its[-1]), linearise, extra_damping)
    with torch.no_grad():
        e0 = energy([p.detach() for p in init]).detach()
    x0 = torch.cat([p.detach() for p in init], dim=-1)
    ok = torch.isfinite(e0) & torch.isfinite(x0).all(-1)
    e0 = torch.where(ok, e0, torch.full_like(e0, float("inf")))
    out = _best_trace(
        torch.cat([e0[None], tr.loss_history]), torch.cat([x0[None], tr.param_history]), nonfinite | tr.nonfinite | ~ok
    )
    out.level_loss_history, out.level_param_history = tuple(coarse_losses), tuple(coarse_params)
    return out


def _fused_ne(config: DOCConfig) -> bool | None:
    """Normal-equation assembly: eager with ``backend="autograd"`` (the reference), else the numba
    kernel where it can run."""
    return False if config.backend == "autograd" else None


def _irls_eps(config: DOCConfig) -> float:
    return config.huber_delta if config.robust == "huber" else IRLS_EPS


#: A returned pose must keep at least this fraction of the starting overlap (pixels with depth that
#: land inside the other image, worst warp of the energy), else the start is returned, flagged
#: ``fell_back``.  The energy is a mean over valid pixels, so an iterate that moves every point out
#: of view scores 0 and would otherwise win; a genuine correction changes the overlap by a few
#: per cent at most.
MIN_OVERLAP_RATIO = 0.5
#: Grid step of the overlap count on the CPU (pixels, each direction).
OVERLAP_STRIDE = 4


def _overlap(warps: Sequence[tuple[Frame, Frame]], poses: Tensor) -> Tensor:
    """``(B,)`` smallest, over the warps ``(src, tgt)`` with poses ``(B, P, 4, 4)`` = ``T_src_tgt``,
    of the number of target pixels with depth whose projection lies inside the source image.

    On the CPU the pixels are counted on a grid of every :data:`OVERLAP_STRIDE`-th pixel, all warps
    in one parallel kernel: the count only enters a ratio against :data:`MIN_OVERLAP_RATIO`, and
    the full count cost about 1 ms per warp at 832x256.
    """
    B, P = poses.shape[:2]
    if NUMBA_AVAILABLE and warps[0][1].depth.device.type == "cpu":
        depth = torch.cat([tgt.depth.expand(B, -1, -1, -1) for _, tgt in warps])
        K = torch.cat([tgt.K.expand(B, 3, 3) for _, tgt in warps])
        T = poses.transpose(0, 1).reshape(P * B, 4, 4)
        return fused_valid_counts(depth, K, T, OVERLAP_STRIDE).reshape(P, B).min(dim=0).values
    counts = []
    for (src, tgt), T in zip(warps, poses.unbind(1)):
        _, _, valid = project_to_source(tgt.points, T, tgt.K)
        counts.append(valid.flatten(1).sum(1))
    return torch.stack(counts, dim=1).min(dim=1).values


def _refuse_lost_overlap(
    tr: _Trace, x0: Tensor, poses: Callable[[Tensor], Tensor], warps: Sequence[tuple[Frame, Frame]]
) -> _Trace:
    """``tr`` with the start (iteration 0, ``x0 (B, D)``) as its result wherever the best iterate kept
    less than :data:`MIN_OVERLAP_RATIO` of the start's overlap."""
    with torch.no_grad():
        start = _overlap(warps, poses(x0))
        best = _overlap(warps, poses(tr.best_params))
    lost = best < MIN_OVERLAP_RATIO * start
    if not bool(lost.any()):
        return tr
    return replace(
        tr,
        best_iteration=torch.where(lost, torch.zeros_like(tr.best_iteration), tr.best_iteration),
        best_params=torch.where(lost[:, None], x0, tr.best_params),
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
            check_tensor(f"explain_{n}", m, ndim=4, channels=1)
            if m.shape[-2:] != img.shape[-2:]:
                raise ValueError(f"explain_{n} is {tuple(m.shape[-2:])} (H, W) but image_{n} is {tuple(img.shape[-2:])}")
            if (m < 0).any() or (m > 1).any():
                raise ValueError(f"explain_{n}: explainability must lie in [0, 1]")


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


def _use_fused(config: DOCConfig, image: Tensor) -> bool:
    """Whether ``config.backend`` selects the fused kernels for ``image``'s device, dtype and shape."""
    if config.backend == "autograd":
        return False
    reason = fused_unsupported_reason(image, config.terms)
    if reason is not None and config.backend == "fused":
        raise ValueError(f"DOCConfig.backend='fused' cannot run here: {reason}; use 'auto' or 'autograd'")
    return reason is None


def _lrs(config: DOCConfig, scale: float = 1.0) -> list[float]:
    lr_t = config.lr if config.lr_translation is None else config.lr_translation
    return [config.lr * scale, lr_t * scale]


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
    # The pyramid is built before broadcasting, so batch-1 images stay batch 1 at every level.
    pyramid = build_pyramid((image_prev, image_cur), (depth_prev, depth_cur), (explain_prev, explain_cur), K, config.pyramid_levels)
    terms = config.terms
    xi0 = pose_log(T_prev_cur)

    def make_level(level: int) -> LevelProblem:
        lv = pyramid[level]
        Kl = lv.K
        prev, cur = _frames(lv.images, lv.depths, lv.explains, Kl, B)
        if _use_fused(config, lv.images[0]):
            problem = FusedProblem.build([prev, cur], Kl, terms)

            def energy(p: Sequence[Tensor]) -> Tensor:
                return problem.pair_energy(torch.cat(p, dim=-1))

            energy.fused_energy_grad = partial(fused_pair_energy_grad, problem)  # type: ignore[attr-defined]

        else:

            def energy(p: Sequence[Tensor]) -> Tensor:
                return pair_energy(torch.cat(p, dim=-1), prev, cur, Kl, terms)

        def linearise(x: Tensor) -> tuple[Tensor, Tensor]:
            return normal_equations(x, pair_poses, [(prev, cur, 1.0), (cur, prev, 1.0)], Kl, terms, _irls_eps(config), _fused_ne(config))

        return energy, linearise

    tr = _coarse_to_fine(make_level, config.pyramid_levels, [xi0[:, :3], xi0[:, 3:]], _lrs(config), config, xi0.new_zeros(6))
    lv = pyramid[0]
    prev, cur = _frames(lv.images, lv.depths, lv.explains, lv.K, B)
    tr = _refuse_lost_overlap(tr, xi0, pair_poses, [(prev, cur), (cur, prev)])
    idx = torch.arange(B, device=xi0.device)
    xi = tr.best_params
    T = pose_exp(xi)
    # Return the caller's own matrix where the initial pose is kept (exact, no exp/log round trip).
    kept = tr.best_iteration == 0
    T = torch.where(kept[:, None, None], T_prev_cur, T)
    return CorrectionResult(
        T=T,
        xi=xi,
        loss=tr.loss_history[tr.best_iteration, idx],
        loss_initial=tr.loss_history[0],
        loss_history=tr.loss_history,
        xi_history=tr.param_history,
        best_iteration=tr.best_iteration,
        fell_back=kept,
        nonfinite=tr.nonfinite,
        level_loss_history=tr.level_loss_history,
        level_xi_history=tr.level_param_history,
    )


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
    pose moves with rate ``prev_lr_scale * lr`` (second-order optimisers: extra damping, see below).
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
    pyramid = build_pyramid(
        (image_pp, image_prev, image_cur), (depth_pp, depth_prev, depth_cur), (explain_pp, explain_prev, explain_cur), K, config.pyramid_levels
    )
    terms = config.terms
    xp, xc = pose_log(T_pp_prev), pose_log(T_prev_cur)
    a = config.alpha

    def make_level(level: int) -> LevelProblem:
        lv = pyramid[level]
        Kl = lv.K
        f0, f1, f2 = _frames(lv.images, lv.depths, lv.explains, Kl, B)
        if _use_fused(config, lv.images[0]):
            problem = FusedProblem.build([f0, f1, f2], Kl, terms)

            def energy(p: Sequence[Tensor]) -> Tensor:
                return problem.triplet_energy(torch.cat(p[:2], -1), torch.cat(p[2:], -1), a)

            energy.fused_energy_grad = lambda x: fused_triplet_energy_grad(problem, x[:, :6], x[:, 6:], a)  # type: ignore[attr-defined]

        else:

            def energy(p: Sequence[Tensor]) -> Tensor:
                return triplet_energy(torch.cat(p[:2], -1), torch.cat(p[2:], -1), f0, f1, f2, Kl, terms, a)

        warps = [(f1, f2, a), (f2, f1, a), (f0, f2, 1 - a), (f2, f0, 1 - a)]

        def linearise(x: Tensor) -> tuple[Tensor, Tensor]:
            return normal_equations(x, triplet_poses, warps, Kl, terms, _irls_eps(config), _fused_ne(config))

        return energy, linearise

    lrs = _lrs(config, config.prev_lr_scale) + _lrs(config)

    # Second-order DOC+: the previous pose gets an extra Marquardt damping 1/prev_lr_scale - 1, so
    # that (were the two poses decoupled) its step is prev_lr_scale times its Gauss-Newton step, as
    # Adam's 10x smaller rate scales its steps.
    extra = torch.cat([xp.new_full((6,), 1 / config.prev_lr_scale - 1), xp.new_zeros(6)])
    tr = _coarse_to_fine(make_level, config.pyramid_levels, [xp[:, :3], xp[:, 3:], xc[:, :3], xc[:, 3:]], lrs, config, extra)
    lv = pyramid[0]
    f0, f1, f2 = _frames(lv.images, lv.depths, lv.explains, lv.K, B)
    tr = _refuse_lost_overlap(tr, torch.cat([xp, xc], -1), triplet_poses, [(f1, f2), (f2, f1), (f0, f2), (f2, f0)])
    idx = torch.arange(B, device=xp.device)
    kept = tr.best_iteration == 0
    xi_prev, xi_cur = tr.best_params[:, :6], tr.best_params[:, 6:]
    T_prev = torch.where(kept[:, None, None], T_pp_prev, pose_exp(xi_prev))
    T_cur = torch.where(kept[:, None, None], T_prev_cur, pose_exp(xi_cur))
    return TripletResult(
        T_prev=T_prev,
        T_cur=T_cur,
        xi_prev=xi_prev,
        xi_cur=xi_cur,
        loss=tr.loss_history[tr.best_iteration, idx],
        loss_initial=tr.loss_history[0],
        loss_history=tr.loss_history,
        xi_history=tr.param_history,
        best_iteration=tr.best_iteration,
        fell_back=kept,
        nonfinite=tr.nonfinite,
        level_loss_history=tr.level_loss_history,
        level_xi_history=tr.level_param_history,
    )
