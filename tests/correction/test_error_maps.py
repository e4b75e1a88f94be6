"""correction.error_maps: Fig. 3's maps are the forward warp term at two poses, as numpy arrays."""

import numpy as np
import torch

from docvo.correction.config import DOCConfig
from docvo.correction.energy import prepare_frame, warp_term
from docvo.correction.error_maps import ErrorMaps, error_maps
from docvo.geometry.se3 import pose_exp
from docvo.synthetic.planes import sliding_plane_frames


def test_maps_are_the_forward_term_before_and_after():
    """At the true pose the error is lower than at a perturbed one; the losses are warp_term's, the
    maps are (H, W) / (H, W, 3) float32 and 0 where the warp is invalid."""
    images, depths, K, T_true = sliding_plane_frames(dtype=torch.float64)
    config = DOCConfig()
    T_off = pose_exp(torch.tensor([[0.0, 0.02, 0.0, 0.03, 0.0, 0.0]], dtype=torch.float64)) @ T_true
    maps = error_maps(1, images[0], images[1], depths[0], depths[1], K[None], T_off, T_true, config)
    assert isinstance(maps, ErrorMaps) and maps.frame == 1
    H, W = depths[1].shape[-2:]
    assert maps.image_cur.shape == maps.warped_before.shape == (H, W, 3)
    assert maps.error_before.shape == maps.error_after.shape == (H, W)
    assert all(a.dtype == np.float32 for a in (maps.image_cur, maps.warped_after, maps.error_before, maps.error_after))
    assert maps.loss_after < maps.loss_before
    term = warp_term(prepare_frame(images[0], depths[0], K[None]), prepare_frame(images[1], depths[1], K[None]),
                     T_true, K[None], config.terms)
    assert maps.loss_after == float(term.loss[0])
    invalid = ~term.valid[0, 0].numpy()
    assert (maps.error_after[invalid] == 0).all() and (maps.warped_after[invalid] == 0).all()
