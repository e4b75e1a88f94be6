"""Compile, or load from numba's disk cache, the fused kernels a set of configurations uses, before
the work that must not pay for it.

numba compiles a kernel on its first call for each combination of argument types and keeps the
machine code on disk (``cache=True``, beside the source).  A process pays for it on its first
correction: about 20 s per optimiser family and dtype on a 2-core machine when the cache is empty,
about 1 s to load it when it is full.  Two places need that cost out of the way:

* timed work (a study row, a benchmark), which would otherwise charge it to whichever row runs
  first;
* several processes starting at once on an empty cache (test workers, Dask workers), which would
  each compile the same kernels.

:func:`warm_up` runs one tiny correction per configuration (two iterations on a 128 x 48 textured
plane at 4 m, nothing rendered) so that every kernel those configurations call is compiled or
loaded in this process and written to the cache for the others.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Iterable

import torch

from docvo.correction.config import DOCConfig
from docvo.correction.pyramid import max_pyramid_levels
from docvo.correction.refine import refine_pair, refine_triplet
from docvo.geometry.se3 import pose_exp

#: The fused backend's optimiser families: Adam's kernels (truncation statistics, energy and
#: gradient) and the second-order ones' (loss-only pass, normal equations); LM uses GN's.
KERNEL_CONFIGS: tuple[DOCConfig, ...] = (DOCConfig(backend="fused"), DOCConfig(backend="fused", optimizer="gauss-newton"))

_H, _W = 48, 128


def _frames(dtype: torch.dtype) -> tuple[list[torch.Tensor], list[torch.Tensor], torch.Tensor]:
    """Three ``(1, 3, H, W)`` images of a smooth texture seen 4 m away, their ``(1, 1, H, W)``
    depths and ``K`` (the texture scrolls by a few pixels per frame, as a sideways step would move it)."""
    v, u = torch.meshgrid(torch.arange(_H, dtype=torch.float64), torch.arange(_W, dtype=torch.float64), indexing="ij")
    images = []
    for shift in (0.0, 1.5, 3.0):
        x = u + shift
        grey = 0.5 + 0.2 * torch.sin(x / 3.0) * torch.cos(v / 4.0) + 0.1 * torch.sin((x + 2 * v) / 7.0)
        images.append(torch.stack([grey, 0.9 * grey, 1.1 * grey - 0.05]).clamp(0, 1)[None].to(dtype))
    depths = [torch.full((1, 1, _H, _W), 4.0, dtype=dtype) for _ in images]
    K = torch.tensor([[100.0, 0.0, (_W - 1) / 2], [0.0, 100.0, (_H - 1) / 2], [0.0, 0.0, 1.0]], dtype=dtype)
    return images, depths, K


def warm_up(configs: Iterable[DOCConfig] = KERNEL_CONFIGS, dtypes: Iterable[torch.dtype] = (torch.float32,),
            triplet: bool = False) -> None:
    """One untimed two-iteration ``refine_pair`` (and ``refine_triplet`` if ``triplet``) per
    configuration and dtype, each configuration's backend, optimiser and pyramid depth kept (the depth clamped to what
    128 x 48 allows): every
    kernel they call is compiled or loaded here and stored in numba's disk cache.

    Args:
        configs: the configurations about to be used (default: one per fused optimiser family).
        dtypes: the image dtypes they will see (the kernels are compiled per dtype).
        triplet: also warm DOC+ (it calls the same kernels with more warps).
    """
    for dtype in dtypes:
        images, depths, K = _frames(dtype)
        step = pose_exp(torch.tensor([0.004, 0.0, 0.0, -0.06, 0.0, 0.0], dtype=torch.float64))[None].to(dtype)
        for cfg in configs:
            cfg = replace(cfg, iterations=2, pyramid_iterations=None,
                          pyramid_levels=min(cfg.pyramid_levels, max_pyramid_levels(_H, _W)))
            refine_pair(images[1], images[2], depths[1], depths[2], K, step, cfg)
            if triplet:
                refine_triplet(*images, *depths, K, step, step, cfg)
