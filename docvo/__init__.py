"""docvo: Deep Online Correction of monocular VO (Zhang et al., ICRA 2021) on synthetic data."""

import os as _os

# OpenMP's default lets idle worker threads spin.  torch's pool and numba's (the fused kernels) each
# have one; on a 2-core machine shared with other processes the spinning made the fused correction
# 3.5x slower (832x256 DOC: 27 ms per iteration against 7.7 ms with passive waiting, load 2.6).
# It must be set before torch is imported (its OpenMP runtime reads it when loaded); an explicit
# OMP_WAIT_POLICY in the environment wins.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
