"""Mesh closed solids into tetrahedra: fTetWild, then bisection down to a maximum edge.

`tetrahedralize` runs fTetWild (the `wildmeshing` bindings, MPL-2.0) on a closed outer
surface and, optionally, nested inner surfaces (a bone's cancellous core inside its
cortex): one conforming mesh whose tetrahedra are labelled by the innermost surface
containing them, the regions sharing their interface nodes. fTetWild was chosen after
measuring the open meshers on the shipped wrist's bones (docs/fe-model.md): it never
returned an inverted element, kept the volume within 0.7%, gave minimum dihedral angles of
7 to 11 degrees and meshes both nested regions in one run; TetGen and meshpy left slivers
(0.2 to 2.5 degrees) and are AGPL; gmsh is GPL and needs X11 libraries.

fTetWild's edge length is a target, not a bound: a third of its edges come out longer
(up to 2.5 times). `refine` then bisects every edge longer than the maximum (Rivara's
longest-edge bisection, all the tetrahedra around an edge at once, so the mesh stays
conforming), so that `max_edge` is what the name says, as the reference study's mesh
(1.8 mm at most) was.

Units: mm. Tetrahedra are 0-based node indices of positive volume in the numbering of
`vsurgery.fe.elements` (C3D4).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np
import trimesh

from vsurgery.errors import ModelError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.fe.meshes import element_volumes
from vsurgery.geometry.collision import signed_distance

_TET = ELEMENT_TYPES["C3D4"]
#: The six edges of a tetrahedron as corner pairs (the C3D10 mid-side order).
TET_EDGES = np.array(_TET.edges)


@dataclass(frozen=True, eq=False)
class TetMesh:
    """Linear tetrahedra of one part.

    nodes : (n, 3) float, mm
    tets : (m, 4) int, 0-based, positive volume
    region : (m,) int, 0 for the outer region, k for the k-th inner surface's inside
    """

    nodes: np.ndarray
    tets: np.ndarray
    region: np.ndarray

    @property
    def volumes(self) -> np.ndarray:
        """(m,) float, mm^3, each tetrahedron's volume."""
        return element_volumes(self.nodes, self.tets, _TET)

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (unique edges (e, 2) int, each tet's edge index (m, 6) int)."""
        pairs = np.sort(self.tets[:, TET_EDGES].reshape(-1, 2), axis=1)
        unique, inverse = np.unique(pairs, axis=0, return_inverse=True)
        return unique, inverse.reshape(-1, 6)

    def edge_lengths(self) -> np.ndarray:
        """(e,) float, mm, the length of every edge."""
        edges, _ = self.edges()
        return np.linalg.norm(self.nodes[edges[:, 0]] - self.nodes[edges[:, 1]], axis=1)


def tetrahedralize(
    outer: trimesh.Trimesh,
    inner: Sequence[trimesh.Trimesh] = (),
    edge: float = 1.8,
    envelope: float = 0.1,
    name: str = "part",
    sizing: Callable[[np.ndarray], float] | None = None,
) -> TetMesh:
    """Return fTetWild's tetrahedra of the solid `outer` (closed, outward, mm), labelled by
    the nested closed surfaces `inner` (each inside the one before).

    edge : mm, the target edge length; envelope : mm, how far the mesh's boundary may lie
    from the input surfaces (fTetWild's epsilon, which decides the element count more than
    the target does: given in mm here, not as a share of the part's size); sizing : the
    target edge length at a point (3,), mm, where it is not `edge` everywhere (on the
    radial construct's capitate at 5 mm, 1.2 mm asked within 3 mm of its screws gave
    tetrahedra whose longest edge is 1.72 mm there and 3.73 mm elsewhere (medians), 1 786
    of them for 676).
    """
    import wildmeshing

    diagonal = float(np.linalg.norm(outer.extents))
    surfaces = (outer, *inner)
    with _silenced():
        mesher = wildmeshing.Tetrahedralizer(
            epsilon=envelope / diagonal, edge_length_r=edge / diagonal, stop_quality=10.0
        )
        mesher.set_log_level(6)  # errors only
        mesher.set_meshes(
            [np.array(s.vertices, dtype=np.float64) for s in surfaces],
            [np.array(s.faces, dtype=np.int32) for s in surfaces],
        )
        if sizing is not None:  # after the meshes: as measured
            mesher.set_sizing_field_from_func(sizing)
        mesher.tetrahedralize()
        nodes, tets, _ = mesher.get_tet_mesh(all_mesh=True)
    nodes = np.asarray(nodes, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    centres = nodes[tets].mean(axis=1)
    keep = signed_distance(outer, centres) > 0.0
    if not keep.any():
        raise ModelError(f"{name}: fTetWild returned no tetrahedra inside the surface")
    tets, centres = tets[keep], centres[keep]
    region = np.zeros(len(tets), dtype=np.int64)
    for k, surface in enumerate(inner, start=1):
        region[signed_distance(surface, centres) > 0.0] = k
    used, tets = np.unique(tets, return_inverse=True)
    tets = tets.reshape(-1, 4)
    mesh = TetMesh(nodes[used], tets, region)
    negative = mesh.volumes < 0.0
    if negative.any():  # fTetWild's own orientation: turn every tet into ours
        mesh = replace(mesh, tets=np.where(negative[:, None], tets[:, [0, 2, 1, 3]], tets))
    return mesh


@contextlib.contextmanager
def _silenced() -> Iterator[None]:
    """Send what native code prints to standard output to /dev/null meanwhile (fTetWild
    prints its progress there whatever its log level)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


#: The most rounds of bisection `refine` runs. Rounds grow with the ratio of the edges to
#: their bound and with how many long edges crowd one place (each round bisects no two of
#: the same tetrahedron): a 30 mm cube meshed at 5 mm took 27, 32 and 40 rounds to 1.8, 1.2
#: and 0.9 mm within 3 mm of a line, and the radial construct's capitate more than 64.
MAX_REFINEMENT_ROUNDS = 1000


def refine(mesh: TetMesh, max_edge: float | Callable[[np.ndarray], np.ndarray]) -> TetMesh:
    """Return `mesh` with every edge longer than `max_edge` (mm; or a function of the
    edges' midpoints (k, 3) mm giving each its longest length (k,), mm) bisected.

    A tetrahedron with a long edge has its longest edge bisected, long or not (Rivara's
    longest-edge bisection: where the bound varies, bisecting a long edge that is not its
    tetrahedron's longest can go on for ever in a sliver, each bisection leaving an edge as
    long). Each round bisects a set of such edges of which no two share a tetrahedron (each
    the most urgent, longest first, ties broken by index, of all its tetrahedra),
    splitting every tetrahedron around it in two through the edge's midpoint: the mesh
    stays conforming and the regions carry over. Boundary midpoints lie on the straight
    boundary edges, so the surface stays within the meshing envelope. Each round bisects at
    least the most urgent edge; `MAX_REFINEMENT_ROUNDS` bounds the rounds.
    """
    nodes, tets, region = mesh.nodes, mesh.tets, mesh.region
    for _ in range(MAX_REFINEMENT_ROUNDS):
        current = TetMesh(nodes, tets, region)
        edges, tet_edges = current.edges()
        length = np.linalg.norm(nodes[edges[:, 0]] - nodes[edges[:, 1]], axis=1)
        if callable(max_edge):
            long = length > max_edge(0.5 * (nodes[edges[:, 0]] + nodes[edges[:, 1]]))
        else:
            long = length > max_edge
        if not long.any():
            return current
        # Priority: longer first; a unique rank breaks ties.
        rank = np.empty(len(edges), dtype=np.int64)
        rank[np.lexsort((np.arange(len(edges)), length))] = np.arange(len(edges))
        marked = long[tet_edges].any(axis=1)
        wanted = np.zeros(len(edges), dtype=bool)  # the longest edge of a marked tet
        wanted[tet_edges[marked, rank[tet_edges[marked]].argmax(axis=1)]] = True
        priority = np.where(wanted, rank, -1)
        best = priority[tet_edges].max(axis=1)  # per tet: its most urgent edge
        # An edge is bisected only if it is the most urgent of every tet around it.
        chosen = wanted.copy()
        chosen[tet_edges[priority[tet_edges] != best[:, None]]] = False
        split = np.flatnonzero(chosen)
        midpoint = np.full(len(edges), -1)
        midpoint[split] = len(nodes) + np.arange(len(split))
        nodes = np.vstack([nodes, 0.5 * (nodes[edges[split, 0]] + nodes[edges[split, 1]])])
        which = np.where(chosen[tet_edges], np.arange(6), -1).max(axis=1)
        cut = which >= 0
        a_local = TET_EDGES[which[cut], 0]
        b_local = TET_EDGES[which[cut], 1]
        middle = midpoint[tet_edges[cut, which[cut]]]
        rows = np.arange(cut.sum())
        # Replacing one end by the midpoint keeps each half's orientation.
        first = tets[cut].copy()
        first[rows, b_local] = middle
        second = tets[cut].copy()
        second[rows, a_local] = middle
        tets = np.vstack([tets[~cut], first, second])
        region = np.concatenate([region[~cut], region[cut], region[cut]])
    bound = "the sizing field's bounds" if callable(max_edge) else f"{max_edge} mm"
    raise ModelError(f"refinement to {bound} did not finish in {MAX_REFINEMENT_ROUNDS} rounds")


def boundary_faces(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the faces on the boundary of a tetrahedral mesh: (elements (f,), faces (f,)),
    each a 0-based tetrahedron and its face index (`vsurgery.fe.elements` order, outward)."""
    corner_faces = np.array(_TET.faces)
    all_faces = tets[:, corner_faces]  # (m, 4, 3)
    key = np.sort(all_faces.reshape(-1, 3), axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = np.flatnonzero(counts[inverse.ravel()] == 1)
    return once // 4, once % 4
