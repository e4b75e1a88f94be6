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

from docvo.correction.config import DOCConfig
from docvo.correction.refine import refine_pair
from docvo.geometry.se3 import pose_exp, relative_pose_error
from docvo.study.perturbations import make_table
from docvo.study.settings import StudyScene, render_study_sequence
from docvo.study.cases import pair_from_sequence
from docvo.study.success import SuccessCriterion
from docvo.study.trials import run_trials
from docvo.testing import strategies as sd
from sim.sequence import generate_sequence

# Its module-scoped fixture is built once per test process: keep the module's tests on one (make test's --dist loadgroup).
pytestmark = [pytest.mark.gl, pytest.mark.xdist_group("rendered_convergence")]

BASIN_ROT_DEG = 0.5
BASIN_TRANS_M = 0.01


@pytest.fixture(scope="module")
def street(gl_context):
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


@pytest.fixture(scope="module")
def street_with_cars(gl_context):
    return render_study_sequence(StudyScene(frames=6, size=(208, 64), seed=0, scene_params={"n_moving_cars": 4}))


def test_masks_with_moving_cars_documented_finding(street_with_cars):
    """Finding, not the paper's claim: on the plain street (moving cars, poles beyond the parking
    lane) the occlusion mask with the paper's d_m = 5 m flags nothing while the renderer's exact
    occlusion is non-empty, because every occluded pixel is farther than 5 m; without d_m it finds
    most occluded pixels; and using both masks changes the success rate by less than 5 points
    (measured on this pair: 60.4% without, 58.3% with).  The ``street-occluders`` variant is the
    counterpart where d_m = 5 m does flag (test below)."""
    from docvo.study.mask_scoring import pair_mask_counts, rates

    q = pair_mask_counts(street_with_cars, 5)
    assert q["occlusion_compensated_dm5"]["truth"] > 0
    assert q["occlusion_compensated_dm5"]["flagged"] == 0
    assert rates(q["occlusion_compensated_no_dm"])["recall"] > 0.8
    p = pair_from_sequence(street_with_cars, 5, explain="gt")
    table = make_table((0.5, 1.0), (0.02, 0.05), trials=12, seed=4)
    crit = SuccessCriterion()
    base = DOCConfig()
    none = run_trials(p, table, DOCConfig(occlusion_mask=False, explainability_mask=False))
    both = run_trials(p, table, base)
    rate_none = crit(none.final_rot_deg, none.final_trans_m).mean()
    rate_both = crit(both.final_rot_deg, both.final_trans_m).mean()
    print(f"\nmoving cars: success without masks {rate_none:.1%}, with both masks {rate_both:.1%}")
    assert rate_both >= rate_none - 0.05


def test_near_occluders_make_the_paper_occlusion_mask_fire(gl_context):
    """The done criterion of the mask variants: on ``street-occluders`` (posts 1.5-1.8 m from the
    camera's path in front of parked vehicles) the compensated occlusion mask with the paper's
    d_m = 5 m flags a measurable share of the exactly occluded pixels (pooled over the 7 pairs of
    seed 5: recall well above 0, precision well above chance), where on the plain street it flags
    nothing (test above)."""
    from docvo.study.mask_scoring import pair_mask_counts, pool, rates

    # render seed 5 itself (a study cell street-occluders-seed5 draws from the variant's own stream seed)
    seq = generate_sequence("street-occluders", 8, (208, 64), seed=5, progress=False)
    c = pool([pair_mask_counts(seq, i) for i in range(1, 8)])["occlusion_compensated_dm5"]
    r = rates(c)
    chance = c["truth"] / (64 * 208 * 7)
    print(f"\nstreet-occluders seed 5, d_m = 5 m: {c}, precision {r['precision']:.2f}, recall {r['recall']:.3f}")
    assert c["tp"] >= 50 and r["recall"] > 0.03 and r["precision"] > 10 * chance


def test_doc_plus_drifts_less_than_doc_over_short_sequences():
    """DOC+ (three frames, previous pose re-refined) ends with a lower ATE than DOC, on average over
    three seeded 12-frame street sequences with the same noisy initial poses (per seed it wins 2 of 3)."""
    import sim.sequence as ss

    from docvo.vo.depth_sources import GroundTruthDepth
    from docvo.metrics.trajectory import ate_rmse
    from docvo.vo.pipeline import run_sequence
    from docvo.vo.pose_sources import NoisyGroundTruthPoses

    ate = {"doc": [], "doc+": []}
    for seed in (0, 1, 2):
        seq = ss.generate_sequence("street", 12, (208, 64), seed=seed, progress=False)
        gt = np.asarray(seq.poses)
        init = NoisyGroundTruthPoses(gt, seed=seed)
        for method in ate:
            run = run_sequence(seq, method, GroundTruthDepth(seq), init, progress=False)
            ate[method].append(ate_rmse(gt, run.poses, "se3"))
    print(f"\nATE per seed: DOC {np.round(ate['doc'], 4)}, DOC+ {np.round(ate['doc+'], 4)}")
    assert np.mean(ate["doc+"]) < np.mean(ate["doc"])
