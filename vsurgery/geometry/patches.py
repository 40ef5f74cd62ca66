"""Cut patches out of triangle surfaces along level lines, and give a patch a smooth edge.

A patch of a surface made of whole triangles has a sawtooth edge that follows them. A
smooth one comes from a field on the surface's vertices: `smoothed_indicator` spreads the
patch's indicator over the surface (a few steps of diffusion over a chosen length), and
`cut_below` keeps where a field is below zero, splitting the triangles the level line
crosses (marching triangles). A vertex the level line passes close to is moved onto it
first, so that no cut leaves a sliver thinner than `snap` of an edge. The new vertices lie
on the surface's edges, so a patch cut from a surface lies on it exactly;
`relaxed_boundary` then straightens the kinks the line takes through irregular triangles,
keeping its vertices on the surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy import sparse

from vsurgery.geometry.collision import closest_points

#: Where the level line crosses an edge closer to an end than this fraction of its length,
#: it is moved through that end: the cut triangles keep sides of at least this fraction.
SNAP = 0.25


@dataclass(frozen=True)
class Cut:
    """A patch cut out of a triangle surface.

    vertices : (k, 3) float, mm. faces : (m, 3) int, wound as the surface's.
    parents, weights : (k, 2) int and (k,) float: vertex i lies at
        (1 - weights[i]) * old[parents[i, 0]] + weights[i] * old[parents[i, 1]] of the
        surface's vertices `old` (a vertex kept whole has weights 0); `carry` moves any
        per-vertex value over the same way.
    """

    vertices: np.ndarray
    faces: np.ndarray
    parents: np.ndarray
    weights: np.ndarray

    def carry(self, values: np.ndarray) -> np.ndarray:
        """Return per-vertex `values` (n, ...) of the surface at the cut's vertices."""
        values = np.asarray(values, dtype=np.float64)
        w = self.weights.reshape(-1, *([1] * (values.ndim - 1)))
        return (1.0 - w) * values[self.parents[:, 0]] + w * values[self.parents[:, 1]]


def cut_below(
    vertices: np.ndarray, faces: np.ndarray, field: np.ndarray, snap: float = SNAP
) -> Cut:
    """Return the part of the surface (`vertices` (n, 3) mm, `faces` (m, 3)) where the
    per-vertex `field` (n,) is at most zero, cut along the zero level line.

    Linear along each edge, the level line enters a triangle through two of its edges:
    the part kept is a triangle or a quadrilateral (split along its shorter diagonal).
    Where the line crosses an edge within `snap` of its length from an end, that end is
    put on the line, so that no sliver is left: a vertex on the kept side by moving the
    line through it, one on the other side by moving it along that edge onto the line
    (the nearest such crossing), so that nothing beyond the line is kept.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    n = len(vertices)
    f = np.asarray(field, dtype=np.float64).copy()
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1, 3)
    a, b = unique[:, 0], unique[:, 1]
    crossing, t = _crossings(f[a], f[b])
    # Each crossing close to an end: (the end, the other end, fraction from the end).
    end = np.concatenate([a[crossing][t < snap], b[crossing][t > 1.0 - snap]])
    other = np.concatenate([b[crossing][t < snap], a[crossing][t > 1.0 - snap]])
    near = np.concatenate([t[t < snap], 1.0 - t[t > 1.0 - snap]])
    f[end[f[end] < 0.0]] = 0.0
    beyond = f[end] > 0.0
    end, other, near = end[beyond], other[beyond], near[beyond]
    # Each vertex moves to its nearest crossing (the least move, in mm).
    order = np.lexsort((near * np.linalg.norm(vertices[other] - vertices[end], axis=1), end))
    end, other, near = end[order], other[order], near[order]
    first = np.ones(len(end), dtype=bool)
    first[1:] = end[1:] != end[:-1]
    end, other, near = end[first], other[first], near[first]
    parents = np.column_stack([np.arange(n)] * 2)
    weights = np.zeros(n)
    parents[end, 1], weights[end] = other, near
    moved = vertices.copy()
    moved[end] = (1.0 - near)[:, None] * vertices[end] + near[:, None] * vertices[other]
    f[end] = 0.0
    crossing, t = _crossings(f[a], f[b])
    edge_vertex = np.full(len(unique), -1)
    edge_vertex[crossing] = n + np.arange(crossing.sum())
    # Each triangle's corners and edge points in order round it: v0, e01, v1, e12, v2, e20.
    on_edge = [edge_vertex[inverse[:, k]] for k in range(3)]
    crossed = [crossing[inverse[:, k]] for k in range(3)]
    below = [f[faces[:, k]] <= 0 for k in range(3)]
    ids = np.stack([x for k in range(3) for x in (faces[:, k], on_edge[k])], axis=1)
    kept = np.stack([x for k in range(3) for x in (below[k], crossed[k])], axis=1)
    count = kept.sum(axis=1)
    order = np.argsort(~kept, axis=1, kind="stable")  # the kept slots first, in order
    polygon = np.take_along_axis(ids, order, axis=1)[:, :4]
    # A point on a crossed edge between its (possibly moved) ends: carry through them.
    ca, cb = a[crossing], b[crossing]
    points = np.vstack([moved, (1.0 - t)[:, None] * moved[ca] + t[:, None] * moved[cb]])
    parents = np.vstack([parents, np.column_stack([ca, cb])])
    weights = np.concatenate([weights, t])
    triangles = polygon[count == 3, :3]
    quads = polygon[count == 4]
    # A quadrilateral splits along its shorter diagonal: the better pair of triangles.
    d02 = np.linalg.norm(points[quads[:, 0]] - points[quads[:, 2]], axis=1)
    d13 = np.linalg.norm(points[quads[:, 1]] - points[quads[:, 3]], axis=1)
    first = d02 <= d13
    split = np.vstack(
        [
            quads[first][:, [0, 1, 2]],
            quads[first][:, [0, 2, 3]],
            quads[~first][:, [1, 2, 3]],
            quads[~first][:, [1, 3, 0]],
        ]
    )
    new_faces = np.vstack([triangles, split])
    used, local = np.unique(new_faces, return_inverse=True)
    return Cut(
        vertices=points[used],
        faces=local.reshape(-1, 3),
        parents=parents[used],
        weights=weights[used],
    )


def _crossings(fa: np.ndarray, fb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return which edges the zero level crosses strictly, and where (fraction from a)."""
    crossing = ((fa < 0) & (fb > 0)) | ((fa > 0) & (fb < 0))
    t = fa[crossing] / (fa[crossing] - fb[crossing])
    return crossing, t


def smoothed_indicator(mesh: trimesh.Trimesh, faces: np.ndarray, length: float) -> np.ndarray:
    """Return the indicator of the patch `faces` of `mesh` smoothed over about `length` mm
    of its surface, per vertex (n,) in [0, 1]: its level 0.5 is a smooth outline of the
    patch.

    At each vertex the indicator starts as the share of the area of its faces that lies in
    the patch, then diffuses over the surface (`diffused`).
    """
    n = len(mesh.vertices)
    inside = np.zeros(len(mesh.faces))
    inside[np.asarray(faces)] = 1.0
    area = np.repeat(np.asarray(mesh.area_faces), 3)
    corners = np.asarray(mesh.faces).ravel()
    share = np.bincount(corners, np.repeat(inside, 3) * area, n) / np.maximum(
        np.bincount(corners, area, n), 1e-300
    )
    return diffused(mesh, share, length)


def diffused(mesh: trimesh.Trimesh, values: np.ndarray, length: float) -> np.ndarray:
    """Return per-vertex `values` (n, ...) of `mesh` spread over about `length` mm of its
    surface.

    Each step takes half of the mean of a vertex's neighbours, which spreads a value by a
    quarter of the squared edge length per direction, so 4 (length / h)^2 steps (h the mean
    edge length) spread it over `length` (at most 400 steps).
    """
    n = len(mesh.vertices)
    edges = np.asarray(mesh.edges_unique)
    adjacency = sparse.coo_matrix(
        (np.ones(2 * len(edges)), (edges.ravel(), edges[:, ::-1].ravel())), shape=(n, n)
    ).tocsr()
    degree = np.maximum(np.asarray(adjacency.sum(axis=1)).ravel(), 1.0)
    degree = degree.reshape(-1, *([1] * (np.ndim(values) - 1)))
    h = float(np.asarray(mesh.edges_unique_length).mean())
    values = np.asarray(values, dtype=np.float64)
    for _ in range(min(int(np.ceil(4.0 * (length / h) ** 2)), 400)):
        values = 0.5 * values + 0.5 * (adjacency @ values) / degree
    return values


def boundary_neighbours(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the boundary vertices of an open surface `faces` (m, 3) and, for each, the
    one before and the one after it along its boundary loop (in the faces' winding)."""
    edges = np.asarray(faces)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    _, inverse, counts = np.unique(
        np.sort(edges, axis=1), axis=0, return_inverse=True, return_counts=True
    )
    rim = edges[counts[inverse.ravel()] == 1]
    n = int(np.asarray(faces).max()) + 1
    after = np.full(n, -1)
    before = np.full(n, -1)
    after[rim[:, 0]] = rim[:, 1]
    before[rim[:, 1]] = rim[:, 0]
    on = np.flatnonzero((after >= 0) & (before >= 0))
    return on, before[on], after[on]


def relaxed_boundary(
    vertices: np.ndarray,
    faces: np.ndarray,
    surface: trimesh.Trimesh,
    iterations: int = 4,
    step: float = 0.5,
) -> np.ndarray:
    """Return `vertices` (k, 3) mm of an open patch lying on `surface` with its boundary
    relaxed: each boundary vertex moves `step` of the way to the midpoint of its two
    neighbours along the boundary, within the patch's tangent plane there, for
    `iterations` rounds, then back onto `surface` (its closest point). The level line of a
    field through irregular triangles kinks where it crosses them; this straightens the
    kinks without moving the interior.

    A move that would turn one of the vertex's triangles over is not made.
    """
    vertices = np.array(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    on, before, after = boundary_neighbours(faces)
    if not len(on):
        return vertices

    def normals_of(points: np.ndarray) -> np.ndarray:
        a, b, c = (points[faces[:, k]] for k in range(3))
        return np.cross(b - a, c - a)

    reference = normals_of(vertices)
    tangent = trimesh.Trimesh(vertices, faces, process=False).vertex_normals[on]
    for _ in range(iterations):
        move = step * (0.5 * (vertices[before] + vertices[after]) - vertices[on])
        move -= np.einsum("ij,ij->i", move, tangent)[:, None] * tangent
        moved = vertices.copy()
        moved[on] += move
        flipped = np.einsum("ij,ij->i", normals_of(moved), reference) <= 0.0
        blocked = np.zeros(len(vertices), dtype=bool)
        blocked[faces[flipped].ravel()] = True
        keep = on[~blocked[on]]
        vertices[keep] = moved[keep]
    vertices[on] = closest_points(surface, vertices[on]).points
    return vertices
