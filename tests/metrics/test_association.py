"""Timestamp association (docvo.metrics.association) pairs exactly the poses evo's associate_trajectories pairs."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from evo.core import sync
from evo.core.trajectory import PoseTrajectory3D
from hypothesis import given, settings, strategies as st

from docvo.metrics.association import AssociationError, associate_timestamps


def _evo_pairs(t_ref: np.ndarray, t_est: np.ndarray, max_diff: float, offset: float) -> tuple[list[int], list[int]]:
    """Indices evo keeps, read back from trajectories whose x coordinate is the pose's index."""
    def traj(t: np.ndarray) -> PoseTrajectory3D:
        xyz = np.zeros((t.size, 3))
        xyz[:, 0] = np.arange(t.size)
        quat = np.tile([1.0, 0.0, 0.0, 0.0], (t.size, 1))
        return PoseTrajectory3D(positions_xyz=xyz, orientations_quat_wxyz=quat, timestamps=t.copy())

    ref, est = sync.associate_trajectories(traj(t_ref), traj(t_est), max_diff=max_diff, offset_2=offset)
    return ref.positions_xyz[:, 0].astype(int).tolist(), est.positions_xyz[:, 0].astype(int).tolist()


@st.composite
def stamp_pairs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, float, float]:
    """A reference at a jittered rate and an estimate at another rate, start and jitter, sometimes
    shuffled (evo's linear-search branch), with an offset and a tolerance around the spacing."""
    n_ref = draw(st.integers(1, 60))
    n_est = draw(st.integers(1, 60))
    dt_ref = draw(st.sampled_from([0.01, 0.033, 0.1]))
    dt_est = dt_ref * draw(st.sampled_from([0.5, 1.0, 1.0, 2.0, 3.0]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    t0 = draw(st.sampled_from([0.0, 1305031102.175304]))  # TUM stamps are Unix seconds
    t_ref = t0 + np.arange(n_ref) * dt_ref + rng.uniform(0, 0.3 * dt_ref, n_ref)
    t_est = t0 + draw(st.floats(-0.2, 0.2)) + np.arange(n_est) * dt_est + rng.uniform(0, 0.3 * dt_ref, n_est)
    if draw(st.booleans()):
        t_est = t_est[rng.permutation(n_est)]
    if draw(st.booleans()):
        t_ref = t_ref[rng.permutation(n_ref)]
    max_diff = draw(st.sampled_from([0.0, 0.005, 0.01, 0.02, 0.1]))
    offset = draw(st.sampled_from([0.0, 0.01, -0.05]))
    return t_ref, t_est, max_diff, offset


@settings(deadline=None)
@given(stamp_pairs())
def test_pairs_equal_evo_associate_trajectories(case):
    t_ref, t_est, max_diff, offset = case
    logging.getLogger("evo").setLevel(logging.ERROR)  # the unsorted branch warns
    try:
        want = _evo_pairs(t_ref, t_est, max_diff, offset)
    except sync.SyncException:
        with pytest.raises(AssociationError, match="no timestamps within"):
            associate_timestamps(t_ref, t_est, max_diff, offset)
        return
    i_ref, i_est = associate_timestamps(t_ref, t_est, max_diff, offset)
    assert (i_ref.tolist(), i_est.tolist()) == want


def test_identical_stamps_pair_every_pose_in_order():
    t = np.arange(50) * 0.1
    i_ref, i_est = associate_timestamps(t, t)
    assert i_ref.tolist() == list(range(50)) and i_est.tolist() == list(range(50))


def test_half_rate_estimate_pairs_every_other_reference_pose():
    """The shorter trajectory keeps all its poses; each takes the nearest reference stamp."""
    t_ref = np.arange(100) * 0.01
    t_est = t_ref[::2] + 0.003
    i_ref, i_est = associate_timestamps(t_ref, t_est)
    assert i_ref.tolist() == list(range(0, 100, 2)) and i_est.tolist() == list(range(50))


def test_offset_shifts_the_estimate():
    t_ref = np.arange(20) * 0.1
    t_est = t_ref + 5.0
    with pytest.raises(AssociationError, match="reference 0.000000..1.900000 s, estimate 5.000000..6.900000 s"):
        associate_timestamps(t_ref, t_est)
    i_ref, i_est = associate_timestamps(t_ref, t_est, offset=-5.0)
    assert i_ref.tolist() == i_est.tolist() == list(range(20))


@pytest.mark.parametrize("bad, match", [
    (([], [0.0]), "non-empty 1-D"),
    (([[0.0]], [0.0]), "non-empty 1-D"),
    (([0.0, np.nan], [0.0]), "non-finite"),
])
def test_bad_stamps_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        associate_timestamps(*bad)


@pytest.mark.parametrize("kwargs, match", [({"max_diff": -1.0}, "max_diff"), ({"max_diff": np.inf}, "max_diff"),
                                           ({"offset": np.nan}, "offset")])
def test_bad_tolerance_or_offset_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        associate_timestamps([0.0], [0.0], **kwargs)


@pytest.mark.parametrize("t_ref, t_est, want", [([0.0, 2.0], [1.0], ([0], [0])), ([1.0], [0.0, 2.0], ([0], [0]))])
def test_a_tie_takes_the_earlier_stamp_as_evo(t_ref, t_est, want):
    got = associate_timestamps(np.array(t_ref), np.array(t_est), max_diff=1.0)
    assert (got[0].tolist(), got[1].tolist()) == want == _evo_pairs(np.array(t_ref), np.array(t_est), 1.0, 0.0)


def test_default_association_tolerance_is_evos_10_ms():
    """Property: by default a stamp 15 ms away is not associated and one 5 ms away is (evo's
    ``--t_max_diff`` default of 0.01 s; a default of 0.02 s would pair the 15 ms stamp)."""
    from docvo.metrics.association import DEFAULT_MAX_DIFF_S, AssociationError, associate_timestamps

    assert DEFAULT_MAX_DIFF_S == 0.01
    ref = [0.0, 1.0, 2.0]
    i_ref, i_est = associate_timestamps(ref, [0.005, 1.015, 2.005])
    assert i_ref.tolist() == [0, 2] and i_est.tolist() == [0, 2]
    with pytest.raises(AssociationError):
        associate_timestamps([1.0], [1.015])
