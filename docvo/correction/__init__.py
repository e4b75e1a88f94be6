"""The online correction DOC / DOC+ (imports geometry only; conventions: ``docs/CONVENTIONS.md``).

config -- DOCConfig, EnergyTerms and the choices (losses, backends, optimisers); torch-free.
refine -- refine_pair (DOC) and refine_triplet (DOC+), the entry points.
results -- CorrectionResult and TripletResult.
method_interface -- the interface of any pose-correction method (PairInput, TripletInput, MethodResult, checks).
doc_methods -- DOC and DOC+ as methods of that interface (what studies and runs call).
problem -- the structure of DOC and DOC+: frames, pose blocks, warps, weights, T_20 = T_10 T_21.
energy -- the autograd energy: prepared frames, one directional error, doc_energy.
photometric, masks -- error maps, truncation M_std, SSIM; occlusion masks.
error_maps -- the forward term's per-pixel error before and after a correction (Fig. 3), as numpy arrays.
objective -- what the optimisers minimise: the Objective protocol, its autograd implementation, the backend choice.
adam -- the one Adam iteration, for every backend.
gauss_newton -- IRLS normal equations with analytic warp Jacobians; Gauss-Newton / Levenberg-Marquardt steps.
guards -- best iterate, non-finite iterates, refusal of a pose that lost the overlap.
pyramid, coarse_to_fine -- image pyramids; the optimiser run level by level.
fused -- the numba CPU kernels of the energy, its gradient and the normal equations.
warm_up -- the fused kernels compiled (or loaded from numba's disk cache) ahead of timed or parallel work.
"""
