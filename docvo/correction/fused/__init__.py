"""The fused CPU path of the correction (numba).

kernels -- the per-pixel kernels (energy passes, valid counts, packing).
packing -- FusedFrames: frames laid out for the kernels.
warp_losses -- the kernels' Python side: losses and dE/dA of warps, valid counts, scope check.
bridge -- FusedObjective: the DOC/DOC+ pose chain around the kernels (an Objective).
normal_equations -- the IRLS normal equations of one warp in one kernel pass.
vector_width -- the vector width the kernels' row loops are compiled for.
"""
