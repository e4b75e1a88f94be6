"""The fused CPU path of the correction (numba).

kernels -- the per-pixel kernels (energy passes, the loss-only and normal-equation passes, valid
    counts, packing).
packing -- FusedFrames: frames laid out for the kernels.
warp_losses -- the kernels' Python side: losses, dE/dA and IRLS normal equations of warps, valid
    counts, scope check.
bridge -- FusedObjective: the DOC/DOC+ pose chain around the kernels (an Objective).
vector_width -- the vector width the kernels' row loops are compiled for.
"""
