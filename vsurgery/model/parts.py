"""Mesh the bodies of a construct: bones (cortical shell and cancellous core), plates and
screws, as quadratic tetrahedra (C3D10), each meshed once for its geometry and sizes.

A `MeshedPart` is one body in its own node numbering: the tetrahedra, the region of each
(``cortical``/``cancellous`` for a bone, the component for an implant) and its boundary
faces. Meshes are cached by the content hash of everything they depend on (the surfaces,
the sizes, the cortical thickness, the mesher's version), so the same bone at the same size
is meshed once (`vsurgery.cache`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from importlib import metadata

import numpy as np
import trimesh

from vsurgery.cache import cached_arrays, content_key
from vsurgery.errors import ModelError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.geometry.boolean import GeometryError, intersection
from vsurgery.model.cortex import cancellous_core
from vsurgery.model.tetmesh import TET_EDGES, TetMesh, boundary_faces, refine, tetrahedralize

C3D10 = ELEMENT_TYPES["C3D10"]
#: Bumped whenever meshing changes what it returns for the same inputs (stale cache
#: entries are then never read).
MESHING_VERSION = "1"


@dataclass(frozen=True, eq=False)
class MeshedPart:
    """One body meshed in quadratic tetrahedra, in its own 0-based node numbering.

    name : the body (``lunate``, ``plate``, ``screw-lunate-1``)
    kind : ``bone``, ``plate`` or ``screw``
    nodes : (n, 3) float, mm; corner nodes first, then one mid-side node per edge
    elements : (m, 10) int, C3D10 connectivity
    region : (m,) int, index into `regions`
    regions : region names (``("cortical", "cancellous")``, ``("plate",)``)
    linear : the linear mesh it was made from (its corner nodes come first in `nodes`)
    """

    name: str
    kind: str
    nodes: np.ndarray
    elements: np.ndarray
    region: np.ndarray
    regions: tuple[str, ...]
    linear: TetMesh

    @cached_property
    def boundary(self) -> tuple[np.ndarray, np.ndarray]:
        """(elements (f,), faces (f,)) of the part's boundary: 0-based element and face
        index (outward, `vsurgery.fe.elements` order)."""
        return boundary_faces(self.linear.tets)

    @cached_property
    def boundary_nodes(self) -> np.ndarray:
        """(f, 6) int, the nodes of each boundary face (corners, then mid-sides)."""
        elements, faces = self.boundary
        pattern = np.array(C3D10.faces)[faces]
        return np.take_along_axis(self.elements[elements], pattern, axis=1)

    @cached_property
    def surface(self) -> trimesh.Trimesh:
        """The boundary as a triangle surface of its corner nodes (outward, mm), face k
        being boundary face k."""
        return trimesh.Trimesh(self.nodes, self.boundary_nodes[:, :3], process=False)

    def moved(self, transform: np.ndarray) -> MeshedPart:
        """Return the part moved by the rigid `transform` (4, 4)."""
        nodes = trimesh.transform_points(self.nodes, transform)
        linear = TetMesh(nodes[: len(self.linear.nodes)], self.linear.tets, self.linear.region)
        return MeshedPart(
            self.name, self.kind, nodes, self.elements, self.region, self.regions, linear
        )


def quadratic(mesh: TetMesh) -> tuple[np.ndarray, np.ndarray]:
    """Return (nodes (n + e, 3) mm, C3D10 connectivity (m, 10)) of a linear tet mesh: its
    nodes, then the midpoint of each of its e edges (straight-sided elements)."""
    edges, tet_edges = mesh.edges()
    midpoints = 0.5 * (mesh.nodes[edges[:, 0]] + mesh.nodes[edges[:, 1]])
    nodes = np.vstack([mesh.nodes, midpoints])
    return nodes, np.hstack([mesh.tets, len(mesh.nodes) + tet_edges])


def _part(name: str, kind: str, linear: TetMesh, regions: tuple[str, ...]) -> MeshedPart:
    nodes, elements = quadratic(linear)
    return MeshedPart(name, kind, nodes, elements, linear.region, regions, linear)


def _mesher_version() -> str:
    try:
        return f"wildmeshing {metadata.version('wildmeshing')}"
    except metadata.PackageNotFoundError:
        return "wildmeshing ?"


def _cached_mesh(
    what: str, parts: list, compute, name: str
) -> TetMesh:  # parts: what the mesh depends on
    key = content_key([MESHING_VERSION, _mesher_version(), what, *parts])

    def arrays() -> dict[str, np.ndarray]:
        mesh = compute()
        return {"nodes": mesh.nodes, "tets": mesh.tets, "region": mesh.region}

    stored = cached_arrays("tetmesh", key, arrays)
    return TetMesh(stored["nodes"], stored["tets"].astype(np.int64), stored["region"])


def mesh_bone(
    name: str,
    surface: trimesh.Trimesh,
    original: trimesh.Trimesh,
    max_edge: float,
    envelope: float,
    cortex: float,
) -> MeshedPart:
    """Return bone `name` meshed: its cortical shell `cortex` mm thick under the surface it
    had before surgery (`original`, where it now lies) and the cancellous core inside,
    within the bone after surgery (`surface`: drilled and reamed), both regions in one
    conforming mesh with no edge longer than `max_edge` mm."""

    def compute() -> TetMesh:
        core = cancellous_core(original, cortex)
        inner = []
        if core is not None:
            try:
                core = intersection(core, surface, name=f"{name} core")
            except GeometryError as exc:
                raise ModelError(f"{name}: cannot cut its cancellous core: {exc}") from None
            if core.volume > 0.0:
                inner = [core]
        linear = tetrahedralize(surface, inner, max_edge, envelope, name)
        return refine(linear, max_edge)

    depends = [
        np.asarray(surface.vertices),
        np.asarray(surface.faces),
        np.asarray(original.vertices),
        np.asarray(original.faces),
        f"{max_edge} {envelope} {cortex}",
    ]
    linear = _cached_mesh("bone", depends, compute, name)
    return _part(name, "bone", linear, ("cortical", "cancellous"))


def mesh_solid(
    name: str, kind: str, surface: trimesh.Trimesh, max_edge: float, envelope: float
) -> MeshedPart:
    """Return the closed solid `surface` (a plate, a screw) meshed in one region called
    `kind`, no edge longer than `max_edge` mm."""

    def compute() -> TetMesh:
        return refine(tetrahedralize(surface, (), max_edge, envelope, name), max_edge)

    depends = [
        np.asarray(surface.vertices),
        np.asarray(surface.faces),
        f"{max_edge} {envelope}",
    ]
    return _part(name, kind, _cached_mesh(kind, depends, compute, name), (kind,))


def shaft_edges() -> np.ndarray:
    """The six corner pairs of a C3D10's edges, in its mid-side order."""
    return TET_EDGES
