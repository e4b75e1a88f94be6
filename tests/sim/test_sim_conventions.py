"""sim.conventions: the one OpenCV -> OpenGL camera conversion, a rotation of pi about the camera's x
axis that is its own inverse and keeps every world point where it is."""

from __future__ import annotations

import numpy as np

from sim.conventions import GL_FROM_CV, gl_pose_from_cv
from sim.trajectories import look_at


def test_the_conversion_is_its_own_inverse_and_batches():
    """``D @ D = I``; converting twice gives the pose back; a stack of poses converts pose by pose."""
    T = np.stack([look_at(np.zeros(3), np.array([1.0, 0.0, 0.0])), look_at(np.array([0.0, 2.0, 1.0]), np.array([3.0, 0.0, 0.5]))])
    assert np.array_equal(GL_FROM_CV @ GL_FROM_CV, np.eye(4))
    assert np.allclose(gl_pose_from_cv(gl_pose_from_cv(T)), T, atol=1e-15)
    assert np.allclose(gl_pose_from_cv(T)[1], gl_pose_from_cv(T[1]))


def test_a_point_in_front_of_the_camera_is_at_negative_gl_z_and_the_same_world_point():
    """An OpenCV point ``z = +2`` (ahead, y down) is the OpenGL point ``z = -2`` (y up), and both
    poses map it to one world point."""
    T_w_cv = look_at(np.array([0.0, 0.0, 1.5]), np.array([10.0, 3.0, 1.0]))
    p_cv = np.array([0.3, 0.2, 2.0, 1.0])
    p_gl = GL_FROM_CV @ p_cv
    assert np.allclose(p_gl, [0.3, -0.2, -2.0, 1.0])
    assert np.allclose(gl_pose_from_cv(T_w_cv) @ p_gl, T_w_cv @ p_cv)
