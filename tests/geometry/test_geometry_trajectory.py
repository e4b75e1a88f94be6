"""The one home of pose arrays (docvo.geometry.trajectory): a Trajectory is checked once, when it is
made, by the one rigidity rule; relative poses, chaining and re-basing are each other's inverses in
float64, for rotations near 0 and near pi too."""

import math
import subprocess
import sys

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from docvo.geometry.rigidity import RIGID_TOLERANCE
from docvo.geometry.se3 import pose_exp
from docvo.geometry.trajectory import Trajectory, as_trajectory, chain_poses, check_poses, rebase_to_first, relative_poses
from docvo.testing import strategies as sd


@st.composite
def trajectories(draw: st.DrawFn, min_size: int = 2, max_size: int = 6) -> np.ndarray:
    """``(N, 4, 4)`` float64 poses ``T_w_c``, each the exponential of a pose vector whose rotation
    angle is drawn with extra weight near 0 and near pi (:func:`docvo.testing.strategies.rotation_angles`)."""
    xi = draw(st.lists(sd.pose_vectors(), min_size=min_size, max_size=max_size))
    return pose_exp(torch.stack(xi)).numpy()


@given(trajectories())
def test_chaining_the_relative_poses_gives_the_rebased_trajectory(poses):
    """``chain(relative(T)) = inv(T_0) T``: the two are inverse operations up to float64 rounding."""
    traj = Trajectory(poses)
    np.testing.assert_allclose(chain_poses(traj.relative()), traj.rebased().poses, atol=1e-9)


@given(st.lists(sd.pose_vectors(), min_size=1, max_size=5))
def test_the_relative_poses_of_a_chain_are_the_chained_poses(xi):
    """``relative(from_relative(R)) = R`` in float64."""
    rel = pose_exp(torch.stack(xi)).numpy()
    np.testing.assert_allclose(Trajectory.from_relative(rel).relative(), rel, atol=1e-9)


@given(trajectories(), sd.pose_vectors())
def test_relative_poses_do_not_depend_on_the_world_frame(poses, xi):
    """Moving the whole trajectory (``T_a_w T``) and re-basing it leave every relative pose as it was."""
    moved = pose_exp(xi[None]).numpy()[0] @ poses
    np.testing.assert_allclose(relative_poses(moved), relative_poses(poses), atol=1e-9)
    np.testing.assert_allclose(Trajectory(moved).rebased().relative(), Trajectory(poses).relative(), atol=1e-9)


@given(trajectories(min_size=1))
def test_a_rebased_trajectory_starts_at_exactly_the_identity(poses):
    rebased = Trajectory(poses).rebased()
    assert np.array_equal(rebased.poses[0], np.eye(4))
    assert np.array_equal(rebase_to_first(poses)[0], np.eye(4))


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-6, math.pi - 1e-6, math.pi])
def test_rotations_near_0_and_pi_chain_rigidly(angle):
    """Fifty frames turning by ``angle`` about a tilted axis stay rigid to float64 precision."""
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    step = pose_exp(torch.tensor([*(angle * axis), 0.1, 0.0, 1.0], dtype=torch.float64)[None]).numpy()
    traj = Trajectory.from_relative(np.repeat(step, 50, axis=0))
    R = traj.poses[:, :3, :3]
    assert np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max() < 1e-12
    np.testing.assert_allclose(traj.relative(), np.repeat(step, 50, axis=0), atol=1e-12)


def test_a_trajectory_is_checked_when_made_and_names_the_pose():
    poses = np.tile(np.eye(4), (4, 1, 1))
    poses[2, :3, :3] *= 1 + 10 * RIGID_TOLERANCE
    with pytest.raises(ValueError, match=r"estimate: pose 2 has a non-rigid rotation block"):
        Trajectory(poses, name="estimate")
    poses[2] = np.eye(4)
    poses[3, 0, 3] = np.nan
    with pytest.raises(ValueError, match="pose 3 has non-finite entries"):
        Trajectory(poses)
    with pytest.raises(ValueError, match=r"expected an \(N, 4, 4\) array"):
        Trajectory(np.eye(4))
    with pytest.raises(ValueError, match="3 poses need 3 finite timestamps"):
        Trajectory(np.tile(np.eye(4), (3, 1, 1)), stamps=[0.0, 1.0])


def test_the_rule_is_the_one_tolerance():
    """A rotation block off by less than RIGID_TOLERANCE is a pose; off by more, it is refused."""
    poses = np.tile(np.eye(4), (1, 1, 1))
    poses[0, 0, 0] += 0.4 * RIGID_TOLERANCE
    check_poses(poses)
    poses[0, 0, 0] += 2 * RIGID_TOLERANCE
    with pytest.raises(ValueError, match=f"tolerance {RIGID_TOLERANCE:g}"):
        check_poses(poses)


def test_a_checked_trajectory_stays_checked():
    """Its arrays are read-only copies and it is not checked again where it is passed on."""
    caller = np.tile(np.eye(4), (3, 1, 1))
    traj = Trajectory(caller, stamps=[0.0, 0.1, 0.2])
    caller[0, 0, 0] = 5.0  # the caller's array is not the trajectory's
    assert traj.poses[0, 0, 0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        traj.poses[0, 0, 0] = 2.0
    with pytest.raises(AttributeError):
        traj.poses = caller
    assert as_trajectory(traj) is traj and len(traj) == 3 and traj.stamps.tolist() == [0.0, 0.1, 0.2]
    assert np.array_equal(traj.rebased().stamps, traj.stamps)


def test_pose_arrays_need_no_torch():
    """The trajectory type, the metrics and the trajectory files import without torch (a file
    reader or an evaluation on a machine without it)."""
    code = ("import sys, docvo.geometry.trajectory, docvo.metrics.trajectory, docvo.data.trajectory_files; "
            "assert 'torch' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
