"""Turn surfaces into distance fields and fields back into surfaces.

`banded_signed_distance` samples the signed distance to a closed surface everywhere,
clipped to a band: exact within it (nearest faces), the sign from a filled voxelisation
further out (`vsurgery.geometry.collision.signed_distance` is the exact one, and measures
nothing beyond its limit). `surface_from_field` extracts a level set by marching cubes
(scikit-image), smooths it without shrinking (Taubin's lambda-mu filter) and decimates it
to a target edge length (quadric decimation, fast-simplification): one closed, outward
surface in mm. Both are signed as `vsurgery.geometry` says: positive inside.
"""

from __future__ import annotations

import numpy as np
import trimesh

from vsurgery.geometry.collision import closest_points


def banded_signed_distance(mesh: trimesh.Trimesh, points: np.ndarray, band: float) -> np.ndarray:
    """Return the signed distance from `points` (n, 3) mm to a closed `mesh`, (n,) mm,
    positive inside, clipped to [-band, band].

    Within two voxels of the surface the sign comes from the nearest face's normal; further
    away, from a filled voxelisation of the solid at a pitch of a quarter of the band (at
    most 0.5 mm), whose surface voxels reach up to a voxel diagonal outside the surface but
    which is robust in concave regions.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    near = closest_points(mesh, points, band)
    distance = np.minimum(near.distance, band)
    pitch = min(band / 4.0, 0.5)
    solid = trimesh.voxel.creation.voxelize(mesh, pitch).fill()
    inside = solid.is_filled(points)
    close = distance < 2.0 * pitch
    if close.any():
        found = np.flatnonzero(close)
        normal = np.asarray(mesh.face_normals)[near.triangle[found]]
        outward = np.einsum("ij,ij->i", points[found] - near.points[found], normal)
        inside[found] = outward < 0
    return np.where(inside, distance, -distance)


def surface_from_field(
    field: np.ndarray,
    origin: np.ndarray,
    spacing: float,
    level: float = 0.0,
    smoothing: int = 10,
    target_edge: float | None = None,
) -> trimesh.Trimesh:
    """Return the closed, outward surface where `field` (nx, ny, nz) equals `level`, the
    solid being where it is above, in mm.

    `origin` (3,) mm is the position of sample [0, 0, 0] and `spacing` the sample pitch,
    mm. The field must be below `level` on its border (pad it), so the surface closes.
    `smoothing` Taubin iterations (shrink and inflate pairs); `target_edge` mm decimates
    to about that mean edge.
    """
    from skimage.measure import marching_cubes

    # Marching cubes takes the solid below the level: turn the field over.
    field, level = -np.asarray(field), -level
    # A sample exactly at the level puts several cube vertices on one point, which merge
    # into zero-area, non-manifold faces: nudge such samples off it.
    field = np.where(np.abs(field - level) < 1e-6 * spacing, level + 1e-6 * spacing, field)
    vertices, faces, _, _ = marching_cubes(field, level=level, spacing=(spacing,) * 3)
    # Marching cubes shares its vertices already; merging by distance would pinch them.
    mesh = trimesh.Trimesh(vertices=vertices + np.asarray(origin), faces=faces, process=False)
    if mesh.volume < 0:
        mesh.invert()
    mesh = smooth(mesh, smoothing)
    if target_edge is not None:
        mesh = decimate(mesh, target_edge)
    return mesh


def smooth(mesh: trimesh.Trimesh, iterations: int) -> trimesh.Trimesh:
    """Return `mesh` smoothed by Taubin's lambda-mu filter, which does not shrink it."""
    if not iterations:
        return mesh
    smoothed = mesh.copy()
    # lambda 0.5, mu -0.52: pass band 1/lambda + 1/mu = 0.077 (Taubin 1995: 0.01 to 0.1);
    # trimesh counts each shrink or inflate half-step as an iteration.
    trimesh.smoothing.filter_taubin(smoothed, lamb=0.5, nu=0.52, iterations=2 * iterations)
    return smoothed


def decimate(mesh: trimesh.Trimesh, target_edge: float) -> trimesh.Trimesh:
    """Return `mesh` decimated to a mean edge of about `target_edge` mm, no edge longer than
    twice that (a mesh already as coarse is returned as it is)."""
    import fast_simplification

    # An equilateral triangle of edge L has area sqrt(3)/4 L^2.
    target_faces = int(mesh.area / (np.sqrt(3.0) / 4.0 * target_edge**2))
    if target_faces >= len(mesh.faces):
        return mesh
    reduction = 1.0 - target_faces / len(mesh.faces)
    vertices, faces = fast_simplification.simplify(
        np.asarray(mesh.vertices, dtype=np.float32), np.asarray(mesh.faces), reduction
    )
    simplified = trimesh.Trimesh(vertices=vertices.astype(np.float64), faces=faces, process=False)
    if simplified.volume < 0:
        simplified.invert()
    # Quadric decimation stretches faces across flat regions (a shaft's sides) to 10 mm
    # and more; split them so no edge exceeds twice the target.
    vertices, faces = trimesh.remesh.subdivide_to_size(
        simplified.vertices, simplified.faces, max_edge=2.0 * target_edge
    )
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
