"""Collision, distance and penetration queries between closed surfaces, through python-fcl.

A `Collider` builds the bounding-volume hierarchy of one surface once; queries take an
optional rigid transform (4, 4) per side, so that a sweep (the fused carpus rotating into
extension) reuses the same hierarchies.

FCL's own penetration depth between two triangle meshes is not the overlap depth (two
spheres overlapping by 1.0 mm report 0.47 mm), so `penetration_depth` measures it from the
vertices of each surface that lie inside the other: exact to the mesh resolution.

`closest_points` answers many point queries against one surface at once (joint gaps,
cartilage thickness), exactly, measuring only the faces that trees of vertices and face
centres cannot rule out; `segment_distances` the closest approach of many pairs of
segments (screw shafts).
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np
import trimesh
from scipy.spatial import cKDTree

from vsurgery.geometry.transforms import RigidTransform


@dataclass(frozen=True)
class Proximity:
    """The closest approach of two surfaces: `distance` in mm (0 when they touch or overlap)
    and the nearest points on each, (3,) float, mm, in the common frame."""

    distance: float
    point_a: np.ndarray
    point_b: np.ndarray


class Collider:
    """The BVH of one closed surface (mm) for repeated collision and distance queries."""

    def __init__(self, mesh: trimesh.Trimesh, name: str = "surface") -> None:
        self.mesh = mesh
        self.name = name
        self._bvh = fcl.BVHModel()
        self._bvh.beginModel(len(mesh.vertices), len(mesh.faces))
        self._bvh.addSubModel(
            np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int32)
        )
        self._bvh.endModel()

    @classmethod
    def of(cls, mesh: trimesh.Trimesh, name: str = "surface") -> Collider:
        """Return the collider of `mesh`, built once per mesh object and kept on it
        (vsurgery never changes a mesh in place: a changed surface is a new mesh, so a
        kept hierarchy cannot go stale)."""
        found = getattr(mesh, "_vsurgery_collider", None)
        if found is None:
            found = cls(mesh, name)
            mesh._vsurgery_collider = found
        return found

    def placed(self, transform: RigidTransform | None = None) -> fcl.CollisionObject:
        """Return an FCL object of this surface moved by `transform` (identity if None)."""
        if transform is None:
            return fcl.CollisionObject(self._bvh, fcl.Transform())
        return fcl.CollisionObject(
            self._bvh, fcl.Transform(np.asarray(transform[:3, :3]), np.asarray(transform[:3, 3]))
        )

    def vertices(self, transform: RigidTransform | None = None) -> np.ndarray:
        """Return the surface's vertices moved by `transform`, (n, 3) float, mm."""
        if transform is None:
            return np.asarray(self.mesh.vertices)
        return trimesh.transform_points(self.mesh.vertices, transform)


def intersects(
    a: Collider,
    b: Collider,
    transform_a: RigidTransform | None = None,
    transform_b: RigidTransform | None = None,
) -> bool:
    """Return whether the surfaces of `a` and `b` intersect (touch or cross)."""
    request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
    return (
        fcl.collide(a.placed(transform_a), b.placed(transform_b), request, fcl.CollisionResult())
        > 0
    )


def cylinder_intersects(
    start: np.ndarray, end: np.ndarray, radius: float, targets: list[Collider]
) -> bool:
    """Return whether the solid cylinder of `radius` mm about the segment from `start` to
    `end` (3,) mm (a screw's shaft) touches any of the `targets` (an exact FCL cylinder,
    no tessellation)."""
    start, end = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    length = float(np.linalg.norm(end - start))
    z = (end - start) / length
    x = np.cross(z, np.eye(3)[int(np.argmin(np.abs(z)))])
    x /= np.linalg.norm(x)
    pose = fcl.Transform(np.column_stack([x, np.cross(z, x), z]), 0.5 * (start + end))
    shaft = fcl.CollisionObject(fcl.Cylinder(radius, length), pose)
    request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
    return any(
        fcl.collide(shaft, target.placed(), request, fcl.CollisionResult()) > 0
        for target in targets
    )


def proximity(
    a: Collider,
    b: Collider,
    transform_a: RigidTransform | None = None,
    transform_b: RigidTransform | None = None,
) -> Proximity:
    """Return the minimum distance between the surfaces of `a` and `b` and where it is."""
    request = fcl.DistanceRequest(enable_nearest_points=True)
    result = fcl.DistanceResult()
    distance = fcl.distance(a.placed(transform_a), b.placed(transform_b), request, result)
    return Proximity(
        max(float(distance), 0.0),
        np.array(result.nearest_points[0]),
        np.array(result.nearest_points[1]),
    )


@dataclass(frozen=True)
class ClosestPoints:
    """The nearest points on a surface to many query points.

    points : (n, 3) float, mm - the nearest surface points (NaN where beyond the limit).
    distance : (n,) float, mm - unsigned distance (inf where beyond the limit).
    triangle : (n,) int - index of the face holding each nearest point (-1 beyond the limit).
    """

    points: np.ndarray
    distance: np.ndarray
    triangle: np.ndarray


def _bounding_spheres(surface: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """Return each face's centre (m, 3) and the radius (m,) of the sphere about it that
    holds the face, mm."""
    triangles = np.asarray(surface.triangles)
    centres = triangles.mean(axis=1)
    radii = np.linalg.norm(triangles - centres[:, None, :], axis=2).max(axis=1)
    return centres, radii


def _face_index(surface: trimesh.Trimesh) -> tuple[np.ndarray, list]:
    """Return the faces' bounding radii (m,) and the face groups with a tree of their
    centres each, kept in the mesh's own cache (dropped if the mesh is changed).

    A face holds a point within d of p only if its centre is within d + its radius of p;
    the few large faces go in a tree of their own so they do not widen every query.
    """
    cached = surface._cache["vsurgery_face_index"]
    if cached is None:
        centres, radii = _bounding_spheres(surface)
        small = radii <= np.percentile(radii, 90)
        groups = [
            (group, cKDTree(centres[group]))
            for group in (np.flatnonzero(small), np.flatnonzero(~small))
            if len(group)
        ]
        cached = surface._cache["vsurgery_face_index"] = (radii, groups)
    return cached


def _faces_near(
    tree: cKDTree,
    radii: np.ndarray,
    points: np.ndarray,
    bound: np.ndarray,
    first_k: int = 16,
) -> tuple[np.ndarray, np.ndarray]:
    """Return (point index, face index) pairs of every face of `tree` (face centres, with
    bounding radii `radii`) whose bounding sphere comes within `bound` (n,) mm of each of
    `points`: a k-nearest query, widened for the points whose k-th neighbour might still
    qualify."""
    rows, faces = [], []
    todo = np.arange(len(points))
    reach = bound + radii.max()
    padded = np.append(radii, 0.0)  # index tree.n marks a missing neighbour
    k = first_k
    while len(todo):
        k = min(k, tree.n)
        distance, index = tree.query(points[todo], k=k, distance_upper_bound=reach[todo].max())
        distance, index = distance.reshape(len(todo), k), index.reshape(len(todo), k)
        within = (index < tree.n) & (distance <= bound[todo, None] + padded[index])
        done = (distance[:, -1] > reach[todo]) | (k == tree.n)
        r, c = np.nonzero(within[done])
        rows.append(todo[done][r])
        faces.append(index[done][r, c])
        todo = todo[~done]
        k *= 3
    return np.concatenate(rows), np.concatenate(faces)


def closest_points(
    surface: trimesh.Trimesh, points: np.ndarray, max_distance: float = np.inf
) -> ClosestPoints:
    """Return the nearest points of `surface` to `points` (n, 3) mm within `max_distance` mm.

    Exact, and vectorised over all points: the nearest vertex bounds each point's distance
    from above, and only faces whose bounding sphere comes within that bound (or within
    `max_distance`, if nearer) are measured. Points farther than `max_distance` cost one
    tree query.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(points)
    nearest = np.full((n, 3), np.nan)
    distance = np.full(n, np.inf)
    triangle = np.full(n, -1, dtype=np.int64)
    radii, groups = _face_index(surface)
    bound, vertex = surface.kdtree.query(points, distance_upper_bound=max_distance + radii.max())
    near = np.flatnonzero(np.isfinite(bound))
    if not len(near):
        return ClosestPoints(nearest, distance, triangle)
    # Tighten the bound with the faces around the nearest vertex, which most often hold
    # the nearest point: the fewer faces the sphere search below has to measure.
    ring = np.asarray(surface.vertex_faces)[vertex[near]]
    r, c = np.nonzero(ring >= 0)
    ring_points = trimesh.triangles.closest_point(surface.triangles[ring[r, c]], points[near[r]])
    ring_gap = np.linalg.norm(ring_points - points[near[r]], axis=1)
    tight = np.full(len(near), np.inf)
    np.minimum.at(tight, r, ring_gap)
    bound[near] = np.minimum(np.minimum(bound[near], tight), max_distance)
    rows, faces = [], []
    for group, tree in groups:
        r, f = _faces_near(tree, radii[group], points[near], bound[near])
        rows.append(r)
        faces.append(group[f])
    rows, faces = np.concatenate(rows), np.concatenate(faces)
    if not len(rows):  # every nearest vertex was beyond reach of a face within the limit
        return ClosestPoints(nearest, distance, triangle)
    on_face = trimesh.triangles.closest_point(surface.triangles[faces], points[near[rows]])
    gap = np.linalg.norm(on_face - points[near[rows]], axis=1)
    order = np.lexsort((gap, rows))  # by point, nearest first
    first = order[np.r_[True, rows[order][1:] != rows[order][:-1]]]
    chosen = near[rows[first]]
    keep = gap[first] <= max_distance
    nearest[chosen[keep]] = on_face[first][keep]
    distance[chosen[keep]] = gap[first][keep]
    triangle[chosen[keep]] = faces[first][keep]
    return ClosestPoints(nearest, distance, triangle)


def segment_distances(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> np.ndarray:
    """Return the minimum distances between segments p0-p1 (k, 3) and q0-q1 (k, 3), mm
    (the closest-point construction of Ericson, Real-Time Collision Detection, 5.1.9)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        s = np.where(
            t < 0.0,
            np.clip(-c / a, 0.0, 1.0),
            np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s),
        )
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(p0 + d1 * s[:, None] - (q0 + d2 * t[:, None]), axis=1)


def signed_distance(
    surface: trimesh.Trimesh, points: np.ndarray, max_distance: float = np.inf
) -> np.ndarray:
    """Return the signed distance of `points` (n, 3) mm to a closed surface, (n,) mm,
    positive inside (`vsurgery.geometry`); NaN for points farther than `max_distance` mm
    from it (inside or out: they are not measured, which is what makes a limit cheaper).

    The nearest point comes from `closest_points`, its sign from the angle-weighted pseudo-
    normal of the face, edge or vertex it lies on, which is exact for a closed manifold
    (Baerentzen and Aanaes, IEEE TVCG 11, 2005).
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    near = closest_points(surface, points, max_distance)
    found = near.triangle >= 0
    if not found.all():
        out = np.full(len(points), np.nan)
        if found.any():
            out[found] = signed_distance(surface, points[found])
        return out
    faces = near.triangle
    with np.errstate(divide="ignore", invalid="ignore"):  # a sliver face has no weights
        weights = trimesh.triangles.points_to_barycentric(
            np.asarray(surface.triangles)[faces], near.points
        )
    on_corner = weights < 1e-9  # a zero weight: the point lies on the opposite edge
    zeros = on_corner.sum(axis=1)
    normal = np.asarray(surface.face_normals)[faces].copy()
    edge = zeros == 1
    if edge.any():
        # trimesh orders a face's edges (0-1, 1-2, 2-0): the edge opposite corner k is k+1.
        which = (np.argmax(on_corner[edge], axis=1) + 1) % 3
        ids = np.asarray(surface.faces_unique_edges)[faces[edge], which]
        normal[edge] = _pseudo_normals(surface)[0][ids]
    corner = zeros >= 2
    if corner.any():
        vertex = np.asarray(surface.faces)[faces[corner], np.argmax(~on_corner[corner], axis=1)]
        normal[corner] = _pseudo_normals(surface)[1][vertex]
    inside = np.einsum("ij,ij->i", points - near.points, normal) < 0.0
    return np.where(inside, near.distance, -near.distance)


def _pseudo_normals(surface: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """Return the edges' pseudo-normals (the sum of their two faces' normals) and the
    vertices' (angle-weighted sum of their faces'), kept in the mesh's own cache."""
    cached = surface._cache["vsurgery_pseudo_normals"]
    if cached is None:
        face_normals = np.asarray(surface.face_normals)
        edge_normals = np.zeros((len(surface.edges_unique), 3))
        np.add.at(
            edge_normals,
            np.asarray(surface.faces_unique_edges).ravel(),
            np.repeat(face_normals, 3, axis=0),
        )
        angles = np.asarray(surface.face_angles)
        vertex_normals = np.zeros((len(surface.vertices), 3))
        np.add.at(
            vertex_normals,
            np.asarray(surface.faces).ravel(),
            (angles[:, :, None] * face_normals[:, None, :]).reshape(-1, 3),
        )
        cached = surface._cache["vsurgery_pseudo_normals"] = (edge_normals, vertex_normals)
    return cached


def depth_inside(points: np.ndarray, container: trimesh.Trimesh) -> np.ndarray:
    """Return how deep each point lies inside a closed surface, (n,) float, mm (0 outside).

    The depth is the `signed_distance` (closest point, signed by the pseudo-normal where it
    lies); only points within the container's bounding box are measured.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    depth = np.zeros(len(points))
    lo, hi = container.bounds
    near = np.all((points >= lo) & (points <= hi), axis=1)
    if near.any():
        depth[near] = np.maximum(signed_distance(container, points[near]), 0.0)
    return depth


def penetration_depth(
    a: Collider,
    b: Collider,
    transform_a: RigidTransform | None = None,
    transform_b: RigidTransform | None = None,
) -> float:
    """Return how far two closed surfaces overlap, mm: the deepest vertex of either inside the
    other (0 when they are apart or only touch).

    A surface wholly inside the other does not cross it and gives 0: test containment (a
    screw in a bone) with `depth_inside` on its vertices instead."""
    if not intersects(a, b, transform_a, transform_b):
        return 0.0
    mesh_a = a.mesh if transform_a is None else a.mesh.copy().apply_transform(transform_a)
    mesh_b = b.mesh if transform_b is None else b.mesh.copy().apply_transform(transform_b)
    return float(
        max(
            depth_inside(mesh_a.vertices, mesh_b).max(initial=0.0),
            depth_inside(mesh_b.vertices, mesh_a).max(initial=0.0),
        )
    )


def overlap_depth(a: Collider, b: Collider, resolution: float) -> float:
    """Return how deep two closed surfaces interpenetrate, mm, measured on the solid they
    share (their manifold3d intersection): the deepest point of its surface, refined to
    edges of at most `resolution` mm, inside either surface (0 when they are apart or only
    touch).

    `penetration_depth` measures only the vertices of each surface, which is exact for fine
    meshes but misses coarse solids that cut through each other with no vertex inside the
    other (two bars crossing), and a surface wholly inside the other; this finds both, and
    is never less than it.
    """
    from vsurgery.geometry.boolean import intersection

    lo = np.maximum(a.mesh.bounds[0], b.mesh.bounds[0])
    if np.any(lo > np.minimum(a.mesh.bounds[1], b.mesh.bounds[1])):
        return 0.0
    if not intersects(a, b) and not (_holds(a.mesh, b.mesh) or _holds(b.mesh, a.mesh)):
        return 0.0
    shared = intersection(a.mesh, b.mesh, name=f"{a.name} and {b.name}")
    if shared.is_empty:
        return 0.0
    points, _ = trimesh.remesh.subdivide_to_size(shared.vertices, shared.faces, resolution)
    deepest = np.maximum(depth_inside(points, a.mesh), depth_inside(points, b.mesh))
    return max(float(deepest.max(initial=0.0)), penetration_depth(a, b))


def _holds(outer: trimesh.Trimesh, inner: trimesh.Trimesh) -> bool:
    """Whether `inner`, whose surface does not cross `outer`'s, lies inside it."""
    if np.any(inner.bounds[0] < outer.bounds[0]) or np.any(inner.bounds[1] > outer.bounds[1]):
        return False
    return bool(depth_inside(inner.vertices[:1], outer)[0] > 0.0)
