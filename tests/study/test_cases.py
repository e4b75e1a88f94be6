"""Convergence-trial cases (docvo.study.cases): a pair or triplet of a sequence's frames with exact
depth and the true relative poses ``T_{i-1<-i}``; the method's input holds the hypotheses and no
truth; frames out of range, a missing mask or missing poses are refused."""

import numpy as np
import pytest
import torch

from docvo.study.cases import pair_from_sequence, triplet_from_sequence
from docvo.synthetic.corridor import corridor_sequence


@pytest.fixture(scope="module")
def seq():
    return corridor_sequence(n_frames=3, size=(32, 16))


def test_pair_holds_frames_i_minus_1_and_i_with_the_true_relative_pose(seq):
    """``pair_from_sequence(seq, i)``: images (1, 3, H, W), depths (1, 1, H, W), float32 ``T_gt =
    inv(T_w_{i-1}) T_w_i``; its method input carries the hypotheses given, not the truth."""
    p = pair_from_sequence(seq, 2)
    P = np.asarray(seq.poses, dtype=np.float64)
    assert p.name == "pair2" and p.image_cur.shape == (1, 3, 16, 32) and p.depth_prev.shape == (1, 1, 16, 32)
    assert p.T_gt.dtype == torch.float32 and np.allclose(p.T_gt.numpy(), np.linalg.inv(P[1]) @ P[2], atol=1e-6)
    assert p.explain_prev is None and p.explain_cur is None
    T = torch.eye(4).expand(3, 4, 4)
    assert p.method_input(T).T_init is T


def test_triplet_starts_the_previous_pose_at_its_truth(seq):
    """The triplet (i-2, i-1, i) holds both true relative poses; its method input gives the previous
    pose's truth for every hypothesis."""
    t = triplet_from_sequence(seq, 2)
    P = np.asarray(seq.poses, dtype=np.float64)
    assert t.name == "triplet2" and len(t.images) == len(t.depths) == 3
    assert np.allclose(t.T_pp_prev_gt.numpy(), np.linalg.inv(P[0]) @ P[1], atol=1e-6)
    assert np.allclose(t.T_prev_cur_gt.numpy(), np.linalg.inv(P[1]) @ P[2], atol=1e-6)
    inp = t.method_input(torch.eye(4).expand(2, 4, 4))
    assert inp.T_pp_prev_init.shape == (2, 4, 4) and torch.equal(inp.T_pp_prev_init[1], t.T_pp_prev_gt)


def test_refusals_name_what_is_wrong(seq):
    """A first frame without its predecessors, an unknown or missing mask and a sequence without
    poses are refused with a message that says which."""
    with pytest.raises(IndexError, match="out of range"):
        pair_from_sequence(seq, 0)
    with pytest.raises(IndexError, match="out of range"):
        triplet_from_sequence(seq, 1)
    with pytest.raises(ValueError, match="explain must be"):
        pair_from_sequence(seq, 1, explain="mask")
    with pytest.raises(ValueError, match="needs the sequence's explainable masks"):
        pair_from_sequence(seq, 1, explain="gt")  # the analytic corridor has none
    with pytest.raises(ValueError, match="ground-truth poses"):
        pair_from_sequence(WithoutPoses(seq), 1)


class WithoutPoses:
    """``inner`` without its poses (a real sequence without ground truth)."""

    poses = None

    def __init__(self, inner):
        self.inner = inner

    def __len__(self):
        return len(self.inner)

    def __getattr__(self, name):
        return getattr(self.inner, name)
