"""Build structured meshes of boxes and pick element faces by where they lie.

For verification cases, tests and benchmarks: a box split into hexahedra, or each hexahedron
into 6 tetrahedra (Kuhn's split, conforming across cells) or 2 wedges, linear or quadratic;
meshes put side by side, bonded where they meet (`weld`) or apart (`stack`, for contact and
ties); the faces of a block where a test holds, as a surface of the model (`block_surface`).
Units: mm.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence

import numpy as np

from vsurgery.errors import ModelError
from vsurgery.fe.elements import ELEMENT_TYPES, ElementType, element_type
from vsurgery.fe.model import ElementBlock, Surface

# Corners of the unit cell in the Abaqus hexahedron order.
_CELL = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
)
# Linear elements of one cell, as cell-corner indices, each of positive volume.
_SPLITS = {
    "hexahedron": ((0, 1, 2, 3, 4, 5, 6, 7),),
    "wedge": ((0, 1, 2, 4, 5, 6), (0, 2, 3, 4, 6, 7)),
    # Kuhn: the six paths from corner 0 to corner 6 along the axes.
    "tetra": ((0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6), (0, 5, 1, 6)),
}


def box(
    size: Sequence[float],
    divisions: Sequence[int],
    element: str = "C3D8",
    origin: Sequence[float] = (0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Return (nodes (n, 3) float mm, connectivity (m, k) int) of a box mesh.

    size : (3,) edge lengths, mm; divisions : (3,) cells along x, y, z; element : any type of
    `vsurgery.fe.elements` (hexahedra are split into 6 tets or 2 wedges, along z). Only the
    nodes the elements use are kept; connectivity is 0-based into them.
    """
    kind = element_type(element)
    nx, ny, nz = (int(d) for d in divisions)
    if min(nx, ny, nz) < 1:
        raise ModelError(f"box divisions {tuple(divisions)} must be positive")
    # Nodes live on a grid of half cells so that mid-side nodes have integer positions.
    shape = np.array([2 * nx + 1, 2 * ny + 1, 2 * nz + 1])
    cells = np.stack(
        np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1
    ).reshape(-1, 3)
    blocks = []
    for split in _SPLITS[kind.shape]:
        corners = _CELL[list(split)]  # (corners, 3) offsets in cells
        points = 2 * corners  # on the half-cell grid
        if kind.order == 2:
            points = np.concatenate([points, [corners[a] + corners[b] for a, b in kind.edges]])
        grid = 2 * cells[:, None, :] + points[None, :, :]  # (cells, k, 3)
        blocks.append(np.ravel_multi_index(grid.transpose(2, 0, 1), shape))
    connectivity = np.stack(blocks, axis=1).reshape(-1, kind.nodes)
    used, connectivity = np.unique(connectivity, return_inverse=True)
    connectivity = connectivity.reshape(-1, kind.nodes)
    half = np.array(size, dtype=float) / (shape - 1)
    nodes = np.array(origin, dtype=float) + np.stack(np.unravel_index(used, shape), -1) * half
    return nodes, connectivity


def weld(
    parts: Sequence[tuple[np.ndarray, np.ndarray]], tolerance: float = 1e-9
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Merge the nodes that several meshes share (within `tolerance` mm) into one node array.

    parts : (nodes (n_i, 3), connectivity (m_i, k_i)) per mesh. Returns (nodes, [each
    connectivity renumbered into them]): meshes that meet on conforming faces become bonded,
    as cartilage extruded from a bone shares the bone's surface nodes.
    """
    everything = np.concatenate([nodes for nodes, _ in parts])
    keys = np.round(everything / tolerance).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # keep the nodes in the order they first appear
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    merged = everything[np.sort(first)]
    offsets = np.cumsum([0] + [len(nodes) for nodes, _ in parts])
    return merged, [rank[inverse.ravel()][conn + offsets[i]] for i, (_, conn) in enumerate(parts)]


def stack(parts: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Put several meshes' nodes in one array, none merged (`weld` merges those they share).

    parts : (nodes (n_i, 3), connectivity (m_i, k_i)) per mesh. Returns (nodes, [each
    connectivity renumbered into them]): meshes that touch stay apart, to be held together
    by contact or a tie.
    """
    offsets = np.cumsum([0] + [len(nodes) for nodes, _ in parts])
    nodes = np.concatenate([nodes for nodes, _ in parts])
    return nodes, [conn + offsets[i] for i, (_, conn) in enumerate(parts)]


def block_surface(
    name: str,
    nodes: np.ndarray,
    blocks: Sequence[ElementBlock],
    block: str,
    inside: Callable[[np.ndarray], np.ndarray],
) -> Surface:
    """Return the surface `name` of the faces of the block named `block` whose nodes all
    satisfy `inside` (as `faces_where`); `blocks` are the model's, in its order, which numbers
    the elements."""
    first = 0
    for candidate in blocks:
        if candidate.name == block:
            elements, faces = faces_where(
                nodes, candidate.connectivity, ELEMENT_TYPES[candidate.element], inside
            )
            return Surface(name, elements + first, faces)
        first += len(candidate.connectivity)
    raise ModelError(f"no element block {block!r} among {[b.name for b in blocks]}")


def element_volumes(nodes: np.ndarray, connectivity: np.ndarray, kind: ElementType) -> np.ndarray:
    """Return the signed volume (mm^3) of each element's corner polyhedron, positive when
    the element is numbered as `vsurgery.fe.elements` says (divergence theorem over its
    outward corner faces, each split into triangles about its first corner)."""
    corners = nodes[connectivity[:, : kind.corners]]
    volume = np.zeros(len(connectivity))
    centre = corners.mean(axis=1)
    for face in range(len(kind.faces)):
        ring = kind.face_corners(face)
        for a, b in itertools.pairwise(ring[1:]):
            p, q, r = corners[:, ring[0]], corners[:, a], corners[:, b]
            volume += np.einsum("ij,ij->i", p - centre, np.cross(q - centre, r - centre)) / 6
    return volume


def faces_where(
    nodes: np.ndarray,
    connectivity: np.ndarray,
    kind: ElementType,
    inside: Callable[[np.ndarray], np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Return (elements, faces), 0-based, of every element face whose nodes all satisfy
    `inside(points (n, 3)) -> (n,) bool`: ``lambda p: np.isclose(p[:, 0], 0)`` picks the faces
    on the plane x = 0."""
    chosen = inside(nodes)
    elements, faces = [], []
    for face, pattern in enumerate(kind.faces):
        on = chosen[connectivity[:, list(pattern)]].all(axis=1)
        elements.append(np.flatnonzero(on))
        faces.append(np.full(on.sum(), face))
    elements, faces = np.concatenate(elements), np.concatenate(faces)
    order = np.lexsort((faces, elements))
    return elements[order], faces[order]
