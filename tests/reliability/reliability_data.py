"""Data helpers of the reliability suite (imported by name: the test directories are not packages)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import torch

from docvo.geometry.se3 import pose_exp
from docvo.synthetic.planes import default_intrinsics, render_planes, textured_plane

H, W = 16, 24
FRAMES, SIZE = 3, (24, 16)  # the tiny on-disk sequence


def plane_frames(H: int = H, W: int = W, dtype: torch.dtype = torch.float32):
    """Three ray-cast frames of one tilted textured plane, camera moving 5 cm along +x a frame.

    Returns ``images (3,) of (1, 3, H, W)``, ``depths (3,) of (1, 1, H, W)``, ``K (3, 3)`` and the
    ground-truth ``T_prev_cur (1, 4, 4)`` of consecutive frames, all in ``dtype``.
    """
    K = default_intrinsics(H, W)
    planes = textured_plane(0)
    images, depths = [], []
    for k in range(3):
        T_w_c = torch.eye(4, dtype=torch.float64)
        T_w_c[0, 3] = 0.05 * k
        img, d, _ = render_planes(planes, T_w_c, K, H, W)
        images.append(img[None].to(dtype))
        depths.append(d[None].to(dtype))
    T = pose_exp(torch.tensor([[0.0, 0.0, 0.0, 0.05, 0.0, 0.0]], dtype=torch.float64)).to(dtype)
    return images, depths, K.to(dtype), T


def write_tiny_sequence(out: Path) -> Path:
    """A 3-frame 24x16 sequence in the sim.io layout (the analytic corridor, no GL), every file present."""
    from docvo.synthetic.corridor import corridor_sequence
    from sim.io import SequenceWriter

    seq = corridor_sequence(FRAMES, SIZE, seed=0)
    writer = SequenceWriter(out)
    for i in range(FRAMES):
        img = (seq.image(i) * 255).round().astype(np.uint8)
        d = seq.depth(i)
        writer.write_frame(SimpleNamespace(
            index=i, image=img, image_right=img, depth=d, dynamic=np.zeros(d.shape, bool), explainable=d > 0,
            occlusion=None if i == 0 else np.zeros(d.shape, bool),
            flow=None if i == 0 else np.zeros((*d.shape, 2), np.float32)))
    writer.finish(seq.K, 0.5, seq.poses, np.arange(FRAMES) / 10.0, {"seed": 0, "frames": FRAMES, "size": list(SIZE)})
    return out
