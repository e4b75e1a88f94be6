"""sim.scenes.plane: one textured square ``distance`` metres along +x, its normal facing the camera
that looks along +x from the origin, turned by ``yaw_deg``; its texture named or read from a file."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import build_scene
from sim.scenes.plane import PlaneParams, plane_pose


def test_the_plane_faces_the_origin_at_its_distance():
    """Object z (the quad's normal) is world -x at ``yaw_deg = 0`` and turns about world z with the
    yaw; the centre sits at (distance, 0, 0)."""
    T = plane_pose(PlaneParams(distance=7.0))
    assert np.allclose(T[:3, 3], [7.0, 0.0, 0.0]) and np.allclose(T[:3, 2], [-1.0, 0.0, 0.0])
    turned = plane_pose(PlaneParams(yaw_deg=90.0))
    assert np.allclose(turned[:3, 2], [0.0, -1.0, 0.0], atol=1e-12)
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3)) and np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


def test_the_default_camera_looks_at_the_plane():
    """Every default camera's optical axis (OpenCV z) points towards +x, where the plane is."""
    scene = build_scene("plane", 0, texture_size=16)
    assert [o.name for o in scene.objects] == ["plane"] and not scene.has_dynamic
    z = scene.default_trajectory(10)[:, :3, 2]
    assert (z[:, 0] > np.cos(np.deg2rad(20))).all()


def test_textures_by_name_or_file(tmp_path):
    """'checker' and 'bricks' are procedural; any other text is an image path (a missing one is refused)."""
    assert build_scene("plane", 0, texture="checker", texture_size=16).textures["plane"].shape == (16, 16, 3)
    with pytest.raises(FileNotFoundError, match="missing or not a readable image"):
        build_scene("plane", 0, texture=str(tmp_path / "none.png"), texture_size=16)
