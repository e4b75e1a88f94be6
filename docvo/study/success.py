"""When a trial counts as converged.

A trial succeeds when the returned relative pose is within ``rot_deg`` degrees and ``trans_m``
metres of the truth (errors of ``E = inv(T_gt) @ T_est``).  The defaults, 0.1 degree and 2 cm, are
a tenth of the smallest rotation step and about twice the energy's own minimum offset that the
basin study measures on ``street`` at 416x128 (forward translation is weakly observable at low
resolution, so a tighter translation threshold would count the energy's bias as failure).  Every
study writes the criterion beside its results.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class SuccessCriterion:
    """Thresholds on the final relative-pose error."""

    rot_deg: float = 0.1
    trans_m: float = 0.02

    def __post_init__(self) -> None:
        for name in ("rot_deg", "trans_m"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"SuccessCriterion.{name} must be positive and finite, got {v}")

    def __call__(self, rot_deg: np.ndarray, trans_m: np.ndarray) -> np.ndarray:
        return (np.asarray(rot_deg) < self.rot_deg) & (np.asarray(trans_m) < self.trans_m)

    def to_dict(self) -> dict:
        return asdict(self)
