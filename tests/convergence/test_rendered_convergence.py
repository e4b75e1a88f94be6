"""Convergence of DOC on rendered street frames (208x64, exact depth, default DOCConfig).

The stated basin comes from the ``basin`` and ``lr`` studies (``docvo study --preset basin``): with
20 Adam iterations at lr 5e-3 DOC converges from rotation-only perturbations up to 0.5 degree and
translation-only perturbations up to 1 cm; beyond that the iteration budget (about ``20 lr`` per
coordinate), not the energy, limits it.  Success: final error < 0.1 deg and < 2 cm
(:class:`docvo.study.success.SuccessCriterion`).
"""

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings, strategies as st

from docvo.correction import DOCConfig, refine_pair
from docvo.geometry import pose_exp, relative_pose_error
from docvo.study.perturbations import make_table
from docvo.study.presets import StudyScene, render_study_sequence
from docvo.study.problems import pair_from_sequence
from docvo.study.success import SuccessCriterion
from docvo.study.trials import run_trials
from docvo.testing import strategies as sd

pytestmark = pytest.mark.gl

BASIN_ROT_DEG = 0.5
BASIN_TRANS_M = 0.01


@pytest.fixture(scope="module")
def street():
    return render_study_sequence(StudyScene(frames=4, size=(208, 64), seed=0))


@pytest.fixture(scope="module")
def street_pairs(street):
    return [pair_from_sequence(street, i) for i in (2, 3)]


@settings(max_examples=10)
@given(st.lists(st.tuples(sd.unit_vectors(), st.floats(0.25, BASIN_ROT_DEG)), min_size=4, max_size=8))
def test_rotation_perturbations_inside_the_basin_are_halved(street_pairs, draws):
    """Every rotation perturbation of 0.25-0.5 degree (any axis, drawn by hypothesis) ends with at
    most half its rotation error."""
    p = street_pairs[1]
    delta = torch.stack([torch.cat([axis * math.radians(a), torch.zeros(3, dtype=torch.float64)]) for axis, a in draws])
    T0 = (p.T_gt.double() @ pose_exp(delta)).float()
    res = refine_pair(p.image_prev, p.image_cur, p.depth_prev, p.depth_cur, p.K, T0)
    r0, _ = relative_pose_error(T0, p.T_gt)
    r1, _ = relative_pose_error(res.T, p.T_gt)
    assert (r1 <= 0.5 * r0).all(), (np.degrees(r0.numpy()), np.degrees(r1.numpy()))


def _rates(record, criterion=SuccessCriterion()):
    ok = criterion(record.final_rot_deg, record.final_trans_m)
    t = record.table
    return {(k, m): ok[(t.kind == k) & (t.magnitude() == m)].mean() for k, m in sorted(set(zip(t.kind, t.magnitude())))}


def test_convergence_frequency_does_not_rise_with_perturbation_size(street_pairs):
    """Frequency of convergence is non-increasing in the perturbation magnitude, for rotation and
    for translation, on a fixed seeded table."""
    table = make_table((0.25, 1.0, 3.0), (0.01, 0.05, 0.2), trials=16, seed=2)
    rates = _rates(run_trials(street_pairs[0], table, DOCConfig()))
    for kind, mags in (("rotation", (0.25, 1.0, 3.0)), ("translation", (0.01, 0.05, 0.2))):
        seq = [rates[(kind, m)] for m in mags]
        assert all(a >= b for a, b in zip(seq, seq[1:])), (kind, seq)
        assert seq[0] > seq[-1]


def test_default_rate_succeeds_inside_the_basin(street_pairs):
    """Default DOCConfig: at least 95% of perturbations inside the stated basin (rotation-only
    <= 0.5 deg, translation-only <= 1 cm) converge."""
    table = make_table((0.1, 0.25, BASIN_ROT_DEG), (0.005, BASIN_TRANS_M), trials=24, seed=3)
    oks = []
    for p in street_pairs:
        rec = run_trials(p, table, DOCConfig())
        oks.append(SuccessCriterion()(rec.final_rot_deg, rec.final_trans_m))
    rate = float(np.concatenate(oks).mean())
    print(f"\nsuccess inside the basin: {rate:.1%} of {sum(len(o) for o in oks)} trials")
    assert rate >= 0.95
