"""Training samples over one or more sequences: target frame, temporal neighbours, stereo partner.

A sequence is anything with the :class:`SequenceLike` interface: ``len``, ``K``, ``baseline``,
``image(i)``, ``image_right(i)``, ``depth(i)``, ``poses`` (what :func:`docvo.data.layouts.open_sequence`
returns for a rendered, KITTI, TUM RGB-D or EuRoC directory, or an in-memory scene such as
:class:`docvo.synthetic.stereo_corridor.StereoCorridor`).  This module imports no renderer.

Sample ``i`` of a sequence is the target frame ``i`` for ``1 <= i <= len - 2`` with sources ``i - 1``
and ``i + 1``.  Frames are brought to the training size by the rules the pipeline uses
(:mod:`docvo.data.resize`: images area-averaged when shrinking, depth by the nearest pixel centre,
``K`` by the half-pixel rule), so the networks train on what they later see.  Resized frames are
cached in memory (about ``2 * 3 * H * W * 4`` bytes a frame).
"""

from __future__ import annotations

from typing import Any, Protocol, Sequence as SequenceType

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import Dataset

from docvo.data.resize import resize_image, resize_nearest, scaled_intrinsics
from docvo.geometry.se3 import pose_inverse


class SequenceLike(Protocol):
    """The part of a sequence (:class:`docvo.data.sequence.Sequence`) that training reads."""

    K: np.ndarray
    baseline: float | None

    def __len__(self) -> int: ...
    def image(self, i: int) -> np.ndarray: ...
    def image_right(self, i: int) -> np.ndarray | None: ...
    def depth(self, i: int) -> np.ndarray | None: ...
    @property
    def poses(self) -> np.ndarray | None: ...


class FrameTriplets(Dataset):
    """Samples ``(prev, cur, next, right)`` with intrinsics, baseline and optional ground truth.

    Each item is a dict of tensors (float32 unless noted)::

        prev, cur, next, right   (3, H, W) images in [0, 1]; right is zeros when has_right is False
        K                        (3, 3) intrinsics at the training size
        baseline                 ()  metres (right camera at +x), 0 when has_right is False
        has_right                ()  bool
        depth                    (1, H, W) ground-truth planar depth of cur, zeros when has_depth is False
        has_depth                ()  bool
        T_prev_cur, T_cur_next   (4, 4) ground-truth relative poses, identity when has_pose is False
        has_pose                 ()  bool

    ``T_prev_cur`` maps points of ``cur`` into ``prev``; ``T_cur_next`` those of ``next`` into ``cur``
    (the Pose-CNN's order for the pairs ``(prev, cur)`` and ``(cur, next)``).
    """

    def __init__(self, sequences: SequenceType[SequenceLike], height: int, width: int) -> None:
        self.sequences = list(sequences)
        if not self.sequences:
            raise ValueError("no training sequences (an empty list was given)")
        self.height, self.width = height, width
        self.index: list[tuple[int, int]] = []
        for s, seq in enumerate(self.sequences):
            if len(seq) < 3:
                raise ValueError(f"sequence {s} has {len(seq)} frames; training needs at least 3")
            self.index += [(s, i) for i in range(1, len(seq) - 1)]
        self.K: list[Tensor] = []
        for seq in self.sequences:
            H, W = seq.image(0).shape[:2]
            self.K.append(torch.from_numpy(scaled_intrinsics(seq.K, (W, H), (width, height))).float())
        self._cache: dict[tuple[str, int, int], Tensor | None] = {}

    def __len__(self) -> int:
        return len(self.index)

    def _frame(self, kind: str, s: int, i: int) -> Tensor | None:
        key = (kind, s, i)
        if key not in self._cache:
            seq = self.sequences[s]
            if kind == "depth":
                d = seq.depth(i)
                value = None if d is None else torch.from_numpy(resize_nearest(np.asarray(d, np.float32), (self.width, self.height)))[None]
            else:
                img = seq.image(i) if kind == "left" else seq.image_right(i)
                if img is not None and not np.isfinite(img).all():  # named here, not as "image_src" deep in the loss
                    raise ValueError(f"sequence {s}, frame {i}: {kind} image has non-finite values (NaN or inf)")
                value = None if img is None else torch.from_numpy(
                    np.ascontiguousarray(resize_image(np.asarray(img, np.float32), (self.width, self.height)))
                ).permute(2, 0, 1).contiguous()
            self._cache[key] = value
        return self._cache[key]

    def __getitem__(self, k: int) -> dict[str, Any]:
        s, i = self.index[k]
        seq = self.sequences[s]
        H, W = self.height, self.width
        right = self._frame("right", s, i) if seq.baseline else None
        depth = self._frame("depth", s, i)
        poses = seq.poses
        item: dict[str, Any] = {
            "prev": self._frame("left", s, i - 1),
            "cur": self._frame("left", s, i),
            "next": self._frame("left", s, i + 1),
            "right": right if right is not None else torch.zeros(3, H, W),
            "has_right": torch.tensor(right is not None),
            "baseline": torch.tensor(float(seq.baseline) if right is not None else 0.0),
            "K": self.K[s],
            "depth": depth if depth is not None else torch.zeros(1, H, W),
            "has_depth": torch.tensor(depth is not None),
            "has_pose": torch.tensor(poses is not None),
        }
        eye = torch.eye(4)
        if poses is None:
            item["T_prev_cur"], item["T_cur_next"] = eye, eye
        else:
            P = torch.as_tensor(np.asarray(poses[i - 1 : i + 2]), dtype=torch.float64)
            item["T_prev_cur"] = (pose_inverse(P[0]) @ P[1]).float()
            item["T_cur_next"] = (pose_inverse(P[1]) @ P[2]).float()
        return item
