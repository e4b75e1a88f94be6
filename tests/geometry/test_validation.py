"""Argument checks (docvo.geometry.validation): depth and explainability have one rule each, the
same for a numpy map and a tensor batch, and tensors meet the one rigidity rule of the files."""

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.geometry.rigidity import RIGID_TOLERANCE, rigid_mask
from docvo.geometry.se3 import pose_exp
from docvo.geometry.validation import MAP, check_depth, check_explainability
from docvo.geometry.validation import rigid_mask as rigid_mask_tensor

VALUES = st.sampled_from([0.0, 0.5, 1.0, 1.5, 80.0, -1e-6, -3.0, float("nan"), float("inf")])


def _accepts(check, name, x, *shape) -> bool:
    try:
        check(name, x, *shape)
        return True
    except (ValueError, TypeError):
        return False


@given(st.lists(VALUES, min_size=6, max_size=6))
def test_a_map_and_a_tensor_batch_meet_one_depth_and_one_explainability_rule(values):
    """The same values are accepted or refused alike, as a numpy (H, W) map or a (1, 1, H, W)
    tensor; depth means finite and >= 0, explainability finite and in [0, 1]."""
    m = np.array(values, dtype=np.float32).reshape(2, 3)
    t = torch.from_numpy(m)[None, None]
    finite = bool(np.isfinite(m).all())
    assert _accepts(check_depth, "d", m, MAP) == _accepts(check_depth, "d", t) == (finite and bool((m >= 0).all()))
    in_unit = finite and bool(((m >= 0) & (m <= 1)).all())
    assert _accepts(check_explainability, "e", m, MAP) == _accepts(check_explainability, "e", t) == in_unit


def test_messages_name_the_argument_and_the_rule():
    with pytest.raises(ValueError, match="depth of frame 3: depth must be >= 0"):
        check_depth("depth of frame 3", -np.ones((2, 2), np.float32), MAP)
    with pytest.raises(ValueError, match=r"depth of frame 3: expected an \(H, W\) map, got shape \(2, 2, 1\)"):
        check_depth("depth of frame 3", np.ones((2, 2, 1), np.float32), MAP)
    with pytest.raises(ValueError, match="explain_prev: expected 1 channel"):
        check_explainability("explain_prev", torch.ones(1, 2, 4, 4))
    with pytest.raises(ValueError, match=r"explain_cur: explainability must lie in \[0, 1\]"):
        check_explainability("explain_cur", torch.full((1, 1, 4, 4), 1.5))


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("defect", [0.3, 0.9, 1.5, 3.0, 30.0])
def test_a_tensor_pose_meets_the_rule_of_the_files(dtype, defect):
    """A rotation block scaled by ``1 + defect * RIGID_TOLERANCE / 3`` (``|det R - 1| ~ defect *
    tol``) is refused by the tensor check exactly when the numpy rule refuses it, in either dtype."""
    T = np.eye(4)[None].copy()
    T[0, :3, :3] *= 1 + defect * RIGID_TOLERANCE / 3
    t = torch.from_numpy(T).to(dtype)
    assert bool(rigid_mask_tensor(t)[0]) == bool(rigid_mask(t.double().numpy())[0]) == (defect < 1.0)


def test_rigidity_check():
    """Rigid poses pass; scaled, sheared, non-finite or wrong-bottom-row ones do not."""
    T = pose_exp(torch.tensor([[0.3, -0.2, 0.1, 1.0, 2.0, -3.0]], dtype=torch.float64)).repeat(5, 1, 1)
    T[1, :3, :3] *= 1.01
    T[2, 0, 1] += 0.01
    T[3, 0, 3] = float("nan")
    T[4, 3, 0] = 0.5
    assert rigid_mask_tensor(T).tolist() == [True, False, False, False, False]
