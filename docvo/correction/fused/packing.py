"""Frames laid out for the fused kernels: padded, interleaved source planes and target planes.

Frames shared by a batch of hypotheses (batch-1 inputs broadcast against ``B`` poses) are stored
once; :class:`FusedFrames` is packed by one kernel straight from the images, depths and ``K`` (the
autograd path's back-projection tensors are never built).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import Tensor

from docvo.correction.energy import Frame
from docvo.correction.fused import kernels  # the kernels exist only where numba does


def _shared(frame: Frame, K: Tensor) -> bool:
    """True when every batch element of ``frame`` holds the same data (broadcast batch-1 inputs)."""
    def bc(x: Tensor) -> bool:
        return x.shape[0] == 1 or x.stride(0) == 0

    tensors = [frame.image, frame.depth] + ([frame.explain] if frame.explain is not None else [])
    same_K = bc(K) or bool((K == K[:1]).all())
    return same_K and all(bc(x) for x in tensors)


class FusedFrames:
    """Frames of one problem batch laid out for the kernels (pose-free, built once per problem).

    Attributes:
        src: ``(F, (H+1) * (W+1) * 4)`` source planes: image (3 channels, zero-filled when ``C < 3``)
            and depth interleaved per pixel, one zero row and column appended (grid_sample's zero
            padding), so the four bilinear neighbours of a sample are two 32-byte runs.
        tgt: ``(F, 4, H, W)`` target planes: depth, image (3 channels).  The back-projected point
            ``d K^-1 [x, y, 1]`` is not stored: the kernels fold ``K^-1`` into the projection.
        kinv: ``(B, 3, 3)`` float64 ``K^-1`` of each batch element.
        xs, ys: ``(W,)``, ``(H,)`` pixel coordinates in the storage dtype.
        explain: ``(E, H, W)``; plane 0 is all ones (frames without a mask, or masks switched off).
        index, explain_index: ``[k][b]`` = plane of frame ``k``, batch element ``b``.
        channels: ``C``.
    """

    def __init__(self, frames: Sequence[Frame], K: Tensor) -> None:
        B, C, H, W = frames[0].image.shape
        if not 1 <= C <= 3:
            raise ValueError(f"the fused kernels handle 1 to 3 image channels, got {C}")
        counts = [1 if _shared(f, K) else B for f in frames]
        n_explain = 1 + sum(n for f, n in zip(frames, counts) if f.explain is not None)
        dt = np.float32 if frames[0].image.dtype == torch.float32 else np.float64
        src = np.empty((sum(counts), H + 1, W + 1, 4), dtype=dt)
        tgt = np.empty((sum(counts), 4, H, W), dtype=dt)
        explain = np.ones((n_explain, H, W), dtype=dt)
        self.kinv = np.linalg.inv(K.detach().to(torch.float64).numpy())
        self.xs, self.ys = np.arange(W, dtype=dt), np.arange(H, dtype=dt)
        self.index: list[list[int]] = []
        self.explain_index: list[list[int]] = []
        k = 0
        e = 1
        for f, n in zip(frames, counts):
            self.index.append([k + (0 if n == 1 else b) for b in range(B)])
            self.explain_index.append([0 if f.explain is None else e + (0 if n == 1 else b) for b in range(B)])
            # Any strides: pack_kernel reads each pixel once, so a channels-last image (an HWC array
            # permuted to CHW) needs no contiguous copy first (about 0.7 ms per 832x256 image).
            image = f.image[:n].detach().numpy()
            depth = f.depth[:n, 0].detach().numpy()
            kernels.pack_kernel(image, depth, src[k : k + n], tgt[k : k + n])
            if f.explain is not None:
                explain[e : e + n] = f.explain[:n, 0].detach().numpy()
                e += n
            k += n
        self.src = src.reshape(src.shape[0], -1)
        self.tgt, self.explain = tgt, explain
        self.channels, self.H, self.W = C, H, W

