"""The frames a convergence trial corrects: two (DOC) or three (DOC+) frames with depth and truth.

Problems come from any ``Sequence`` (``docvo.data.sequence``: rendered, real, or analytic) and a depth
source (``docvo.vo.depth_sources``: exact, noised, a directory or a network); the explainability mask is
``"none"``, ``"gt"`` (the renderer's static-Lambertian mask) or ``"network"`` (the depth source's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch
from torch import Tensor

from docvo.correction.method_interface import PairInput, TripletInput
from docvo.geometry.trajectory import relative_poses
from docvo.vo.depth_sources import DepthSource, GroundTruthDepth, image_batch

ExplainSource = Literal["none", "gt", "network"]


@dataclass(frozen=True)
class PairCase:
    """Frames ``i-1`` (prev) and ``i`` (cur): images ``(1, 3, H, W)``, depths ``(1, 1, H, W)``,
    ``K (3, 3)``, the true ``T_gt = T_prev_cur (4, 4)`` and optional explainability ``(1, 1, H, W)``.
    A method is given :meth:`method_input`, which holds everything but the truth."""

    name: str
    image_prev: Tensor
    image_cur: Tensor
    depth_prev: Tensor
    depth_cur: Tensor
    K: Tensor
    T_gt: Tensor
    explain_prev: Tensor | None = None
    explain_cur: Tensor | None = None

    def method_input(self, T_init: Tensor) -> PairInput:
        """The method-interface input for hypotheses ``T_init (B, 4, 4)``."""
        return PairInput(self.image_prev, self.image_cur, self.depth_prev, self.depth_cur, self.K, T_init,
                         self.explain_prev, self.explain_cur)


@dataclass(frozen=True)
class TripletCase:
    """Frames ``i-2, i-1, i``; ``T_pp_prev_gt = T_{i-2<-i-1}``, ``T_prev_cur_gt = T_{i-1<-i}``."""

    name: str
    images: tuple[Tensor, Tensor, Tensor]
    depths: tuple[Tensor, Tensor, Tensor]
    K: Tensor
    T_pp_prev_gt: Tensor
    T_prev_cur_gt: Tensor
    explains: tuple[Tensor | None, Tensor | None, Tensor | None] = (None, None, None)

    def method_input(self, T_init: Tensor) -> TripletInput:
        """The method-interface input for current-pose hypotheses ``T_init (B, 4, 4)``; the previous
        pose starts at its truth (as if refined at the previous frame)."""
        T_prev = self.T_pp_prev_gt[None].expand(len(T_init), 4, 4)
        return TripletInput(self.images, self.depths, self.K, T_prev, T_init, self.explains)


def _frame(seq: Any, depth: DepthSource, explain: ExplainSource, i: int) -> tuple[Tensor, Tensor, Tensor | None]:
    img = image_batch(seq.image(i))
    d = torch.from_numpy(np.ascontiguousarray(depth.depth(i, img), dtype=np.float32))[None, None]
    if explain == "none":
        m = None
    elif explain == "gt":
        raw = seq.explainable_mask(i)
        if raw is None:
            raise ValueError(f"explain='gt' needs the sequence's explainable masks; frame {i} has none")
        m = torch.from_numpy(np.asarray(raw, dtype=np.float32))[None, None]
    elif explain == "network":
        raw = depth.explainability(i, img)
        if raw is None:
            raise ValueError("explain='network' needs a depth source that predicts explainability")
        m = torch.from_numpy(np.asarray(raw, dtype=np.float32))[None, None]
    else:
        raise ValueError(f"explain must be 'none', 'gt' or 'network', got {explain!r}")
    return img, d, m


def _relative(seq: Any, i: int) -> Tensor:
    """The true ``T_{i-1<-i}`` (:func:`docvo.geometry.trajectory.relative_poses`) from the sequence's
    poses, in float32 as a method is given it."""
    if seq.poses is None:
        raise ValueError("convergence trials need ground-truth poses; the sequence has none")
    return torch.from_numpy(relative_poses(np.asarray(seq.poses, dtype=np.float64)[i - 1 : i + 1])[0]).float()


def _check_index(seq: Any, i: int, first: int) -> None:
    if not first <= i < len(seq):
        raise IndexError(f"frame {i} out of range: need {first} <= i < {len(seq)}")


def pair_from_sequence(seq: Any, i: int, depth: DepthSource | None = None, explain: ExplainSource = "none") -> PairCase:
    """The pair ``(i-1, i)`` of ``seq``; ``depth`` defaults to the sequence's exact depth."""
    _check_index(seq, i, 1)
    depth = depth or GroundTruthDepth(seq)
    ip, dp, mp = _frame(seq, depth, explain, i - 1)
    ic, dc, mc = _frame(seq, depth, explain, i)
    K = torch.as_tensor(np.asarray(seq.K), dtype=torch.float32)
    return PairCase(f"pair{i}", ip, ic, dp, dc, K, _relative(seq, i), mp, mc)


def triplet_from_sequence(seq: Any, i: int, depth: DepthSource | None = None, explain: ExplainSource = "none") -> TripletCase:
    """The triplet ``(i-2, i-1, i)`` of ``seq``."""
    _check_index(seq, i, 2)
    depth = depth or GroundTruthDepth(seq)
    frames = [_frame(seq, depth, explain, j) for j in (i - 2, i - 1, i)]
    K = torch.as_tensor(np.asarray(seq.K), dtype=torch.float32)
    return TripletCase(
        f"triplet{i}",
        tuple(f[0] for f in frames),
        tuple(f[1] for f in frames),
        K,
        _relative(seq, i - 1),
        _relative(seq, i),
        tuple(f[2] for f in frames),
    )
