"""Settings of the online correction: :class:`DOCConfig`, its choices and the paper's defaults.

Every default is stated once, here: the energy's terms in :class:`EnergyTerms`, everything else
in :class:`DOCConfig` (whose energy fields take :class:`EnergyTerms`'s defaults).  The module
imports neither torch nor numpy, so that a command line can derive its choices and defaults from it
without loading them.  Conventions (frames, pose vector, image range): ``docs/CONVENTIONS.md``.
"""

from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass
from typing import Literal

#: Default Adam rate (per coordinate: radians and metres share it, as in the paper, which does not
#: give its value).  Chosen on *tuning* seeds and judged on confirmatory ones: ``docvo study --preset
#: lr --seeds 1000-1015 --tuning-seeds 100-107`` (street, 208x64, 1408 trials per rate and cell,
#: rates 1e-4 ... 5e-2; ``make confirmatory``), rule "highest success among rates within 50 % of the
#: best median final rotation error": the tuning seeds choose 5e-3, and on the confirmatory seeds no
#: rate of the grid beats it by 2 points (non-inferiority, Holm over 7: better than six, 2e-3 within
#: the margin, +1.3 points [-0.6, +3.2]; docs/studies.md).  A separate, larger translation rate
#: (``lr_translation``) helps on the street and hurts in the room (the basin study).
DEFAULT_LR = 5e-3

LossName = Literal["l1_truncated", "l1", "ssim"]
LOSSES: tuple[str, ...] = ("l1_truncated", "l1", "ssim")
OcclusionForm = Literal["printed", "compensated"]
OCCLUSION_FORMS: tuple[str, ...] = ("compensated", "printed")
Backend = Literal["auto", "fused", "autograd"]
BACKENDS: tuple[str, ...] = ("auto", "fused", "autograd")
Optimizer = Literal["adam", "gauss-newton", "levenberg-marquardt"]
OPTIMIZERS: tuple[str, ...] = ("adam", "gauss-newton", "levenberg-marquardt")
Robust = Literal["truncation", "huber"]
ROBUST: tuple[str, ...] = ("truncation", "huber")


@dataclass(frozen=True)
class EnergyTerms:
    """Which terms and masks the DOC energy uses (the energy's part of :class:`DOCConfig`); the
    defaults are the paper's (see :class:`DOCConfig` for each field)."""

    loss: LossName = "l1_truncated"
    occlusion: bool = True
    occlusion_form: OcclusionForm = "compensated"
    explainability: bool = True
    d_max: float = 5.0
    occlusion_tol: float = 0.02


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
            (to round-off): ``"fused"`` (:mod:`docvo.correction.fused`: one numba kernel per pass,
            CPU, float32/float64, losses ``"l1"``/``"l1_truncated"``; an error where it cannot run),
            ``"autograd"`` (:mod:`docvo.correction.energy` through PyTorch autograd: every device,
            dtype and loss, the reference), or ``"auto"`` (fused where it can run, else autograd).
            Gauss-Newton/LM use the backend for the energy (acceptance and best iterate) and for
            their normal equations: one fused kernel pass per warp
            (:meth:`docvo.correction.fused.bridge.FusedObjective.normal_equations`), or eager
            PyTorch with ``"autograd"`` (:mod:`docvo.correction.gauss_newton`, the reference).
        optimizer: ``"adam"`` (the paper), ``"gauss-newton"`` (IRLS Gauss-Newton step on the same
            energy, :mod:`docvo.correction.gauss_newton`) or ``"levenberg-marquardt"`` (the same step
            with Marquardt damping ``H + lambda diag(H)``, accepted only where the DOC energy
            decreases).  Second-order optimisers support the losses ``"l1_truncated"`` and ``"l1"``.
        lm_lambda0: initial LM damping ``lambda``.
        lm_up: factor on ``lambda`` after a rejected LM step (> 1).
        lm_down: factor on ``lambda`` after an accepted LM step (in (0, 1)).
        robust: IRLS weights of the second-order optimisers on the per-channel residuals ``e``:
            ``"truncation"`` = the energy's own L1 (``1 / max(|e|, IRLS_EPS)``, masks and truncation
            as in the energy), ``"huber"`` = Huber weights ``1 / max(|e|, huber_delta)`` on top of
            the same masks.  Adam ignores it.
        huber_delta: Huber threshold on a channel residual (image units in [0, 1]).
        pyramid_levels: coarse-to-fine levels (:mod:`docvo.correction.pyramid`), for every
            optimiser; 1 (default) = the input resolution only, exactly the single-level
            optimisation.  Level ``l`` has images, explainability and intrinsics at ``1/2^l`` (2x2
            block means, half-pixel rule) and depth by the harmonic mean of one-surface 2x2 blocks
            (mixed blocks invalid).  The optimiser runs coarsest first; each level starts from the
            previous level's best iterate (by that level's energy), and the returned pose is the
            best, by the *finest* level's energy, of the initial pose and the finest level's
            iterates (:mod:`docvo.correction.coarse_to_fine`).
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
    loss: LossName = EnergyTerms.loss
    occlusion_mask: bool = EnergyTerms.occlusion
    occlusion_form: OcclusionForm = EnergyTerms.occlusion_form
    explainability_mask: bool = EnergyTerms.explainability
    d_max: float = EnergyTerms.d_max
    occlusion_tol: float = EnergyTerms.occlusion_tol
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
        if isinstance(self.betas, list) and len(self.betas) == 2:  # as read back from a config.json
            object.__setattr__(self, "betas", tuple(self.betas))
        b1, b2 = self.betas if isinstance(self.betas, tuple) and len(self.betas) == 2 else (None, None)
        if not all(isinstance(b, numbers.Real) and 0 <= b < 1 for b in (b1, b2)):
            raise ValueError(f"DOCConfig.betas must be two numbers in [0, 1) (Adam's decay rates), got {self.betas!r}")
        if not (isinstance(self.eps, numbers.Real) and 0 < self.eps < 1):
            raise ValueError(f"DOCConfig.eps must be a number in (0, 1) (Adam's denominator guard), got {self.eps!r}")
        if not self.d_max > 0:  # inf is allowed: no d_m, every pixel goes through the depth test
            raise ValueError(f"DOCConfig.d_max must be positive (inf disables d_m), got {self.d_max}")
        if self.lr_translation is not None and not (0 < self.lr_translation < float("inf")):
            raise ValueError(f"DOCConfig.lr_translation must be positive or None, got {self.lr_translation}")
        if not 0 <= self.alpha <= 1:
            raise ValueError(f"DOCConfig.alpha must be in [0, 1], got {self.alpha}")
        if self.loss not in LOSSES:
            raise ValueError(f"DOCConfig.loss must be one of {LOSSES}, got {self.loss!r}")
        if self.occlusion_form not in OCCLUSION_FORMS:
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
        """The energy's part of the settings."""
        return EnergyTerms(
            loss=self.loss,
            occlusion=self.occlusion_mask,
            occlusion_form=self.occlusion_form,
            explainability=self.explainability_mask,
            d_max=self.d_max,
            occlusion_tol=self.occlusion_tol,
        )

    def to_dict(self) -> dict:
        """The settings as a JSON-ready dict (field name -> value)."""
        return asdict(self)
