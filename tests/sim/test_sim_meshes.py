"""sim.meshes: every primitive's faces are counter-clockwise seen from the side its normals point to,
texture coordinates are metres over the tile size, and transforms, concatenation and bad meshes
behave as stated."""

from __future__ import annotations

import numpy as np
import pytest

from sim import meshes
from sim.trajectories import look_at

PRIMITIVES = {
    "box": meshes.box((2.0, 1.0, 3.0)),
    "quad": meshes.quad(2.0, 1.0),
    "cylinder": meshes.cylinder(0.5, 2.0),
    "uv_sphere": meshes.uv_sphere(1.0),
}


@pytest.mark.parametrize("name", PRIMITIVES)
def test_faces_are_counter_clockwise_seen_from_the_normals(name):
    """Each triangle's winding normal ``(v1 - v0) x (v2 - v0)`` points the way its vertices' normals do
    (triangles of no area, as the sphere's at its poles, have no winding), and the normals are unit vectors."""
    m = PRIMITIVES[name]
    v = m.vertices[m.faces]
    winding = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    has_area = np.linalg.norm(winding, axis=1) > 1e-12
    assert has_area.mean() > 0.8
    assert (np.einsum("fi,fi->f", winding, m.normals[m.faces].mean(1))[has_area] > 0).all()
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0)


def test_box_has_flat_faces_and_uv_in_tiles():
    """A box: 24 vertices, 12 triangles, vertices on its faces; uv spans extent / tile on each face."""
    m = meshes.box((2.0, 1.0, 3.0), tile=0.5)
    assert len(m.vertices) == 24 and m.n_faces == 12
    assert np.allclose(np.abs(m.vertices).max(0), [1.0, 0.5, 1.5])
    assert m.uv.max() == pytest.approx(3.0 / 0.5)


def test_transform_and_concatenate():
    """A rigid transform moves positions and turns normals; concatenation offsets the second mesh's indices."""
    T = look_at(np.array([1.0, 2.0, 3.0]), np.array([4.0, 2.0, 3.0]))
    q = meshes.quad(1.0, 1.0)
    moved = meshes.transform(q, T)
    assert np.allclose(moved.vertices, q.vertices @ T[:3, :3].T + T[:3, 3]) and np.allclose(moved.normals, T[:3, 2])
    both = meshes.concatenate([q, moved])
    assert len(both.vertices) == 8 and np.array_equal(both.faces[2:], q.faces + 4)


def test_bad_meshes_are_refused():
    """Mismatched arrays, faces out of range, non-positive box extents or nothing to concatenate: ValueError."""
    q = meshes.quad(1.0, 1.0)
    with pytest.raises(ValueError, match="must agree in V"):
        meshes.MeshData(q.vertices, q.normals[:3], q.uv, q.faces)
    with pytest.raises(ValueError, match="out of range"):
        meshes.MeshData(q.vertices, q.normals, q.uv, q.faces + 2)
    with pytest.raises(ValueError, match="extents must be positive"):
        meshes.box((1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="nothing to concatenate"):
        meshes.concatenate([])
