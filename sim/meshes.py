"""Small textured triangle meshes built with numpy (no file assets).

Every mesh carries per-vertex normals and texture coordinates in *metres divided by the tile
size*, so a texture repeats every ``tile`` metres whatever the object's size (textures wrap with
GL_REPEAT). Faces are counter-clockwise seen from the side the normals point to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeshData:
    """A triangle mesh in its own (object) frame.

    Attributes:
        vertices: (V, 3) float64 positions in metres.
        normals: (V, 3) float64 unit normals.
        uv: (V, 2) float64 texture coordinates (repeat units).
        faces: (F, 3) int64 vertex indices.
    """

    vertices: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    faces: np.ndarray

    def __post_init__(self) -> None:
        v = len(self.vertices)
        if self.vertices.shape != (v, 3) or self.normals.shape != (v, 3) or self.uv.shape != (v, 2):
            raise ValueError("vertices (V,3), normals (V,3) and uv (V,2) must agree in V")
        if self.faces.ndim != 2 or self.faces.shape[1] != 3:
            raise ValueError(f"faces must be (F, 3), got {self.faces.shape}")
        if len(self.faces) and (self.faces.min() < 0 or self.faces.max() >= v):
            raise ValueError("face index out of range")

    @property
    def n_faces(self) -> int:
        return len(self.faces)


def transform(mesh: MeshData, T: np.ndarray) -> MeshData:
    """Apply a rigid transform (4, 4) to positions and normals."""
    R, t = T[:3, :3], T[:3, 3]
    return MeshData(mesh.vertices @ R.T + t, mesh.normals @ R.T, mesh.uv, mesh.faces)


def concatenate(meshes: list[MeshData]) -> MeshData:
    """Merge meshes into one (indices offset)."""
    if not meshes:
        raise ValueError("nothing to concatenate")
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    return MeshData(
        np.concatenate([m.vertices for m in meshes]),
        np.concatenate([m.normals for m in meshes]),
        np.concatenate([m.uv for m in meshes]),
        np.concatenate([m.faces + o for m, o in zip(meshes, offsets)]),
    )


def _quad_faces(n: int) -> np.ndarray:
    """Faces for ``n`` quads whose vertices are stored 4 at a time, ordered (0, 1, 2, 3) CCW."""
    base = 4 * np.arange(n)[:, None]
    return np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])


def box(extents: tuple[float, float, float], tile: float = 1.0) -> MeshData:
    """Axis-aligned box centred at the origin, 24 vertices (flat faces), 12 triangles."""
    half = np.asarray(extents, dtype=np.float64) / 2.0
    if np.any(half <= 0):
        raise ValueError(f"box extents must be positive, got {extents}")
    eye = np.eye(3)
    # in-plane texture axes (a, b) with a x b = n; on the four vertical faces b is +z, so
    # textures stand upright (facades keep their windows level)
    axes = {0: lambda s: (s * eye[1], eye[2]), 1: lambda s: (-s * eye[0], eye[2]),
            2: lambda s: (s * eye[0], eye[1])}
    verts, norms, uvs = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = sign * eye[axis]
            a, b = axes[axis](sign)
            ha, hb = half @ np.abs(a), half @ np.abs(b)
            for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                verts.append(n * (half @ np.abs(n)) + a * sa * ha + b * sb * hb)
                norms.append(n)
                uvs.append(((sa + 1) * ha, (sb + 1) * hb))
    return MeshData(np.array(verts), np.array(norms), np.array(uvs) / tile, _quad_faces(6))


def quad(width: float, height: float, tile: float = 1.0) -> MeshData:
    """Rectangle in the object's xy plane centred at the origin, normal +z, 2 triangles."""
    hw, hh = width / 2.0, height / 2.0
    v = np.array([[-hw, -hh, 0], [hw, -hh, 0], [hw, hh, 0], [-hw, hh, 0]], dtype=np.float64)
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    uv = (v[:, :2] + [hw, hh]) / tile
    return MeshData(v, n, uv, _quad_faces(1))


def cylinder(radius: float, height: float, sections: int = 8, tile: float = 1.0,
             cap: bool = True) -> MeshData:
    """Vertical cylinder standing on the object's z = 0 plane (axis +z), optional top cap."""
    ang = np.linspace(0.0, 2 * np.pi, sections + 1)
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1)
    verts = np.concatenate([ring * radius, ring * radius + [0, 0, height]])
    norms = np.concatenate([ring, ring])
    s = ang * radius
    uv = np.concatenate([np.stack([s, np.zeros_like(s)], 1), np.stack([s, np.full_like(s, height)], 1)])
    i = np.arange(sections)
    j = i + sections + 1
    faces = np.concatenate([np.stack([i, i + 1, j + 1], 1), np.stack([i, j + 1, j], 1)])
    side = MeshData(verts, norms, uv / tile, faces)
    if not cap:
        return side
    centre = np.array([[0.0, 0.0, height]])
    cverts = np.concatenate([centre, ring[:-1] * radius + [0, 0, height]])
    cfaces = np.stack([np.zeros(sections, int), 1 + i, 1 + (i + 1) % sections], 1)
    top = MeshData(cverts, np.tile([0.0, 0.0, 1.0], (len(cverts), 1)), cverts[:, :2] / tile, cfaces)
    return concatenate([side, top])


def uv_sphere(radius: float, rings: int = 6, segments: int = 10, tile: float = 1.0) -> MeshData:
    """Sphere centred at the origin, smooth normals, ``2 * rings * segments`` triangles."""
    theta = np.linspace(0.0, np.pi, rings + 1)[:, None]
    phi = np.linspace(0.0, 2 * np.pi, segments + 1)[None, :]
    n = np.stack(np.broadcast_arrays(np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                                     np.cos(theta)), axis=-1).reshape(-1, 3)
    uv = np.stack(np.broadcast_arrays(phi * radius, theta * radius), axis=-1).reshape(-1, 2)
    idx = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    faces = np.concatenate([np.stack([a, d, c], 1), np.stack([a, c, b], 1)])
    return MeshData(n * radius, n, uv / tile, faces)


def ribbon(points: np.ndarray, headings: np.ndarray, arclength: np.ndarray,
           left: float, right: float, z: float = 0.0, tile: float = 1.0) -> MeshData:
    """Horizontal strip along a 2-D path (world xy, z up), normal +z.

    Args:
        points: (N, 2) path points; headings: (N,) direction of travel in radians (from +x);
        arclength: (N,) distance along the path in metres.
        left, right: lateral offsets in metres of the strip's two edges, positive to the left
            of the direction of travel (``left > right``).
        z: height of the strip.
    """
    if not left > right:
        raise ValueError(f"need left > right offsets, got left={left}, right={right}")
    normal_left = np.stack([-np.sin(headings), np.cos(headings)], axis=1)
    edges = [points + normal_left * off for off in (right, left)]
    n = len(points)
    verts = np.concatenate([np.column_stack([e, np.full(n, z)]) for e in edges])
    uv = np.concatenate([np.stack([np.full(n, off), arclength], 1) for off in (right, left)])
    i = np.arange(n - 1)
    faces = np.concatenate([np.stack([i, i + 1, n + i + 1], 1), np.stack([i, n + i + 1, n + i], 1)])
    return MeshData(verts, np.tile([0.0, 0.0, 1.0], (2 * n, 1)), uv / tile, faces)


def wall_ribbon(points: np.ndarray, headings: np.ndarray, arclength: np.ndarray, lateral: float,
                z0: float, z1: float, tile: float = 1.0) -> MeshData:
    """Vertical strip along a 2-D path at ``lateral`` metres left of it, from height z0 to z1,
    facing the path (its normal points towards the path's centre line)."""
    if not z1 > z0:
        raise ValueError("need z1 > z0")
    normal_left = np.stack([-np.sin(headings), np.cos(headings)], axis=1)
    base = points + normal_left * lateral
    n = len(points)
    verts = np.concatenate([np.column_stack([base, np.full(n, z)]) for z in (z0, z1)])
    facing = -np.sign(lateral) if lateral != 0 else 1.0
    normals = np.tile(np.column_stack([normal_left * facing, np.zeros(n)]), (2, 1))
    uv = np.concatenate([np.stack([arclength, np.full(n, z)], 1) for z in (z0, z1)])
    i = np.arange(n - 1)
    faces = np.concatenate([np.stack([i, i + 1, n + i + 1], 1), np.stack([i, n + i + 1, n + i], 1)])
    return MeshData(verts, normals, uv / tile, faces)
