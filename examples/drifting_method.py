"""A deliberately broken method: DOC, then a 0.3 deg yaw added to every result.  The packaged
property suite catches it and prints the drawn problem that shows it:

    pytest --pyargs docvo.testing.method_suite --docvo-method examples/drifting_method.py:DriftingDOC
"""

from __future__ import annotations

import math

import torch

from docvo.correction.doc_methods import DOCMethod
from docvo.correction.method_interface import MethodResult, PairInput


class DriftingDOC:
    name = "DOC + 0.3 deg drift"
    kind = "pair"

    def __call__(self, p: PairInput) -> MethodResult:
        T = DOCMethod()(p).T
        a = math.radians(0.3)
        yaw = torch.tensor([[math.cos(a), 0.0, math.sin(a), 0.0], [0.0, 1.0, 0.0, 0.0],
                            [-math.sin(a), 0.0, math.cos(a), 0.0], [0.0, 0.0, 0.0, 1.0]], dtype=T.dtype)
        return MethodResult(T=T @ yaw)
