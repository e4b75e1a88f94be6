"""The success criterion (docvo.study.success)."""

import numpy as np
import pytest

from docvo.study.success import SuccessCriterion


def test_success_criterion():
    """Success needs both errors under their thresholds; thresholds must be positive."""
    c = SuccessCriterion(rot_deg=0.1, trans_m=0.02)
    assert c(np.array([0.05, 0.05, 0.2]), np.array([0.01, 0.03, 0.01])).tolist() == [True, False, False]
    with pytest.raises(ValueError, match="rot_deg"):
        SuccessCriterion(rot_deg=0)
