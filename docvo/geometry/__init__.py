"""Geometry (imports nothing of docvo but :mod:`docvo.errors`; conventions: ``docs/CONVENTIONS.md``).

so3 -- ``[v]_x``, the SO(3) exponential and logarithm (torch, with numpy twins of the exponential).
se3 -- the paper's pose vector ``(r, t)``, transforms ``T_a_b``, inverse and composition (numpy twins).
camera -- pixel grids, back-projection, the projection, intrinsics scaling.
warp -- inverse warping: back-project the target, move into the source, project, sample bilinearly.
point_cloud -- coloured point clouds: one frame's back-projected depth, a map of frames moved by their poses.
validation -- checks of images, depths, explainability, poses and intrinsics with messages naming the argument.
rigidity -- the one rule and tolerance of a rigid transform, and its numpy check (no torch).
trajectory -- Trajectory (poses T_w_c plus optional stamps, checked once), relative poses, chaining, re-basing (no torch).
"""
