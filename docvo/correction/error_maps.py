"""Per-pixel photometric error maps of one frame pair before and after correction (paper, Fig. 3).

The forward term of the DOC energy, ``E_prev^cur``: ``I_prev`` warped into the current frame with
``D_cur`` and ``T_prev_cur`` (:func:`docvo.correction.energy.warp_term`), at the initial and at the refined pose.
:class:`ErrorMaps` holds numpy arrays only: it is what :func:`docvo.viz.run_plots.plot_error_maps` draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor

from docvo.correction.config import DOCConfig
from docvo.correction.energy import WarpTerm, prepare_frame, warp_term


@dataclass(frozen=True)
class ErrorMaps:
    """Fig. 3 material for frame ``frame`` (``cur``), all ``(H, W)`` or ``(H, W, 3)`` numpy arrays.

    ``warped_*`` is the reconstructed current image and ``error_*`` the per-pixel photometric error
    before any masking or truncation (L1 channel mean, or the SSIM mix when ``config.loss`` is
    ``"ssim"``), both 0 where the warp is invalid (no depth, behind the camera or outside the
    image); ``loss_*`` is the term's masked mean, the value the optimiser sees.
    """

    frame: int
    image_cur: NDArray[np.float32]
    warped_before: NDArray[np.float32]
    warped_after: NDArray[np.float32]
    error_before: NDArray[np.float32]
    error_after: NDArray[np.float32]
    loss_before: float
    loss_after: float


def error_maps(
    frame: int,
    image_prev: Tensor,
    image_cur: Tensor,
    depth_prev: Tensor,
    depth_cur: Tensor,
    K: Tensor,
    T_before: Tensor,
    T_after: Tensor,
    config: DOCConfig,
    explain_cur: Tensor | None = None,
) -> ErrorMaps:
    """Error maps of the forward warp at ``T_before`` and ``T_after`` (``(1, 4, 4)`` ``T_prev_cur``).

    Images ``(1, 3, H, W)``, depths and mask ``(1, 1, H, W)``, ``K (1, 3, 3)``, one dtype.
    """
    with torch.no_grad():
        src = prepare_frame(image_prev, depth_prev, K)
        tgt = prepare_frame(image_cur, depth_cur, K, explain_cur)
        terms = [warp_term(src, tgt, T, K, config.terms) for T in (T_before, T_after)]

    def img(x: Tensor) -> NDArray[np.float32]:
        return x[0].permute(1, 2, 0).numpy().astype(np.float32)

    def err(t: WarpTerm) -> NDArray[np.float32]:
        return (t.error * t.valid)[0, 0].numpy().astype(np.float32)

    return ErrorMaps(
        frame=frame,
        image_cur=img(image_cur),
        warped_before=img(terms[0].warped * terms[0].valid),
        warped_after=img(terms[1].warped * terms[1].valid),
        error_before=err(terms[0]),
        error_after=err(terms[1]),
        loss_before=float(terms[0].loss[0]),
        loss_after=float(terms[1].loss[0]),
    )
