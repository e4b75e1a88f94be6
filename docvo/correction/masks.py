"""Masks of the DOC energy: occlusion (two forms), explainability and validity.

All masks are ``(B, 1, H, W)`` on the *target* frame of a warp, 1 = the pixel enters the energy.

Occlusion, as printed in the paper (after Gordon et al.):
``M_o = [Pi(D_tgt, T, D_src, K) > D_tgt  or  D_tgt > d_m]``, i.e. keep a pixel when the source depth
sampled where it lands is larger than the *target* depth.  That comparison ignores how far the point
moved along the viewing axis: under forward motion the backward warp (current -> previous) sees every
point about ``t_z`` closer in the current frame, so it flags visible points.  The motion-compensated
form compares the sampled source depth with the transformed point's own source-frame ``z``:
``[D_src(p') > z_src(p) (1 - tol)  or  D_tgt > d_m]``.  Both forms use the same relative tolerance
``tol`` (the printed one as ``D_src(p') > D_tgt(p) (1 - tol)``): with a strict ``>`` and no tolerance,
a static scene under pure lateral motion, where the two depths are equal, would be flagged
everywhere, and bilinear depth samples blend.  The testbed measures both against exact occlusion; ``d_m`` (5 m in the paper) keeps far pixels, where estimated depth is unreliable.
"""

from __future__ import annotations

from torch import Tensor

from docvo.correction.config import OcclusionForm


def occlusion_mask(
    depth_tgt: Tensor,
    depth_src_sampled: Tensor,
    z_src: Tensor,
    form: OcclusionForm = "compensated",
    d_max: float = 5.0,
    rel_tol: float = 0.02,
) -> Tensor:
    """Occlusion mask ``M_o`` (1 = visible in the source, keep).

    Args:
        depth_tgt: ``(B, 1, H, W)`` target depth ``D_tgt``.
        depth_src_sampled: ``(B, 1, H, W)`` source depth ``D_src`` sampled at the warped positions.
        z_src: ``(B, 1, H, W)`` z of the transformed target points in the source frame.
        form: ``"printed"`` (the paper's formula, literally) or ``"compensated"``.
        d_max: ``d_m`` in metres; pixels with ``D_tgt > d_max`` are always kept.
        rel_tol: relative depth tolerance of both forms.
    """
    if form == "printed":
        visible = depth_src_sampled > depth_tgt * (1 - rel_tol)
    elif form == "compensated":
        visible = depth_src_sampled > z_src * (1 - rel_tol)
    else:
        raise ValueError(f"occlusion form must be 'printed' or 'compensated', got {form!r}")
    return visible | (depth_tgt > d_max)
