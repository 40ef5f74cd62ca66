"""Mesh the bodies of a construct: bones (cortical shell and cancellous core), plates and
screws, as quadratic tetrahedra (C3D10), each meshed once for its geometry and sizes.

A `MeshedPart` is one body in its own node numbering: the tetrahedra, the region of each
(``cortical``/``cancellous`` for a bone, the component for an implant) and its boundary
faces. Meshes are cached by the content hash of everything they depend on (the surfaces,
the sizes, the cortical thickness, the mesher's version), so the same bone at the same size
is meshed once (`vsurgery.cache`).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from functools import cached_property
from importlib import metadata
from typing import Any

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from vsurgery.cache import cache_path, cached_arrays, content_key
from vsurgery.errors import ModelError, VSurgeryError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.geometry.boolean import GeometryError, intersection
from vsurgery.model.cortex import cancellous_core
from vsurgery.model.tetmesh import TetMesh, boundary_faces, refine, tetrahedralize

C3D10 = ELEMENT_TYPES["C3D10"]
#: A boundary face of a meshed bone is on a patch of the bone's surface (a joint's, a
#: cartilage layer's base) when its centre lies this close to the patch, mm: the mesh
#: follows the surface within the meshing envelope, and a face across the patch's outline
#: has its centre a good part of an edge away.
ON_PATCH_MM = 0.3
#: Bumped whenever meshing changes what it returns for the same inputs (stale cache
#: entries are then never read).
MESHING_VERSION = "1"
#: The cache entries' name (`vsurgery.cache`).
CACHE_NAME = "tetmesh"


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


@dataclass(frozen=True, eq=False)
class MeshJob:
    """One body to mesh: a bone (`kind` ``bone``, with its `original` surface and `cortex`
    thickness: `mesh_bone`) or a plate or screw (`mesh_solid`).

    refinements : the zones meshed finer than `max_edge` (`Refinement`, `Sizing`): the
        bone around a screw meshed as finely as the screw, so that the screw bonded to it
        is not held by elements twice its diameter; the bone under a joint's cartilage, so
        that a small articular patch is carried by more than a few wedges
    """

    name: str
    kind: str
    surface: trimesh.Trimesh
    max_edge: float
    envelope: float
    original: trimesh.Trimesh | None = None
    cortex: float = 0.0
    refinements: tuple[Refinement, ...] = ()

    def __reduce__(self):
        # To a worker process as plain arrays: a surface carries caches (its boolean solid,
        # ray and search trees) that do not pickle.
        def arrays(mesh):
            return None if mesh is None else (np.asarray(mesh.vertices), np.asarray(mesh.faces))

        return (
            _job,
            (self.name, self.kind, arrays(self.surface), self.max_edge, self.envelope,
             arrays(self.original), self.cortex, self.refinements),
        )  # fmt: skip

    @property
    def key(self) -> str:
        """The content hash of everything the mesh depends on (its cache key)."""
        parts = [np.asarray(self.surface.vertices), np.asarray(self.surface.faces)]
        if self.original is not None:
            parts += [np.asarray(self.original.vertices), np.asarray(self.original.faces)]
        settings = f"{self.kind} {self.max_edge} {self.envelope} {self.cortex}"
        for zone in self.refinements:
            settings += zone.token
            parts.append(zone.segments if len(zone.segments) else zone.points)
        return content_key([MESHING_VERSION, _mesher_version(), settings, *parts])

    @property
    def sizing(self) -> Sizing | None:
        """The edge length wanted at each point (None: `max_edge` everywhere)."""
        if not self.refinements:
            return None
        return Sizing(self.refinements, self.max_edge)

    @property
    def cached(self) -> bool:
        """Whether the mesh is in the cache already."""
        return cache_path(CACHE_NAME, self.key).is_file()

    def compute(self) -> TetMesh:
        """Mesh the body (no cache)."""
        inner = []
        if self.kind == "bone":
            assert self.original is not None
            core = cancellous_core(self.original, self.cortex)
            if core is not None:
                try:
                    core = intersection(core, self.surface, name=f"{self.name} core")
                except GeometryError as exc:
                    raise ModelError(
                        f"{self.name}: cannot cut its cancellous core: {exc}"
                    ) from None
                if core.volume > 0.0:
                    inner = [core]
        sizing = self.sizing
        linear = tetrahedralize(
            self.surface, inner, self.max_edge, self.envelope, self.name, sizing
        )
        return refine(linear, self.max_edge if sizing is None else sizing.limit)

    def run(self) -> MeshedPart:
        """Return the meshed part, from the cache or meshed now (and cached)."""

        def arrays() -> dict[str, np.ndarray]:
            mesh = self.compute()
            return {"nodes": mesh.nodes, "tets": mesh.tets, "region": mesh.region}

        stored = cached_arrays(CACHE_NAME, self.key, arrays)
        linear = TetMesh(stored["nodes"], stored["tets"].astype(np.int64), stored["region"])
        regions = ("cortical", "cancellous") if self.kind == "bone" else (self.kind,)
        return _part(self.name, self.kind, linear, regions)


def _job(name, kind, surface, max_edge, envelope, original, cortex, refinements) -> MeshJob:
    """Rebuild a `MeshJob` from `MeshJob.__reduce__`'s arrays."""

    def mesh(arrays):
        return None if arrays is None else trimesh.Trimesh(*arrays, process=False)

    return MeshJob(
        name, kind, mesh(surface), max_edge, envelope, mesh(original), cortex, refinements
    )


#: fTetWild's tetrahedra come out with their longest edge about this many times the size
#: its sizing field asks (the median, on the radial construct's capitate, 5 mm elsewhere:
#: 2.62, 1.72, 1.25 mm where 1.8, 1.2, 0.9 were asked): the field asks for that much less.
SIZING_OVERSHOOT = 1.45


@dataclass(frozen=True, eq=False)
class Refinement:
    """A zone of a body meshed finer: within `reach` mm of any of `segments` (k, 2, 3) mm
    (a screw's axis from head to tip) or of any of `points` (m, 3) mm (the vertices of a
    joint's articular patch), no edge longer than `edge` mm. One of the two is given."""

    edge: float
    reach: float
    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 3)))
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", np.asarray(self.segments, np.float64))
        object.__setattr__(self, "points", np.asarray(self.points, np.float64).reshape(-1, 3))

    @property
    def token(self) -> str:
        """What the zone adds to its body's cache key (besides its geometry)."""
        if len(self.segments):
            return f" fine {self.edge} {self.reach} bounded longest-edge"
        return f" near points {self.edge} {self.reach}"

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.points)

    def near(self, points: np.ndarray) -> np.ndarray:
        """Whether each of `points` (n, 3) mm lies in the zone, (n,) bool."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        near = np.zeros(len(points), dtype=bool)
        if len(self.points):
            near |= np.isfinite(self._tree.query(points, distance_upper_bound=self.reach)[0])
        if len(self.segments):
            for start in range(0, len(points), SEGMENT_CHUNK):
                chunk = points[start : start + SEGMENT_CHUNK]
                near[start : start + len(chunk)] |= (
                    segment_distances(chunk, self.segments) <= self.reach
                ).any(axis=1)
        return near


#: Points whose distances to a zone's segments are taken at a time (memory: this times the
#: segments times 24 bytes).
SEGMENT_CHUNK = 20_000


@dataclass(frozen=True)
class Sizing:
    """The longest edge wanted at a point, mm: the finest edge of the `zones` it lies in,
    `coarse_edge` outside them; fTetWild's sizing field, which it samples on its own
    background mesh, is asked for `SIZING_OVERSHOOT` times less in the zones, and `refine`
    then bisects every edge longer than `limit`."""

    zones: tuple[Refinement, ...]
    coarse_edge: float

    def __call__(self, point) -> float:
        """What fTetWild is asked for at `point` (3,), mm."""
        edge = float(self.limit(np.asarray(point, dtype=np.float64).reshape(1, 3))[0])
        return edge / SIZING_OVERSHOOT if edge < self.coarse_edge else edge

    def limit(self, points: np.ndarray) -> np.ndarray:
        """The longest edge allowed at `points` (k, 3), mm (k,): what `refine` bounds."""
        edge = np.full(len(points), self.coarse_edge)
        for zone in self.zones:
            inside = zone.near(points)
            edge[inside] = np.minimum(edge[inside], zone.edge)
        return edge

    def near(self, points: np.ndarray) -> np.ndarray:
        """Whether each of `points` (k, 3) lies in a zone, (k,) bool."""
        return self.limit(points) < self.coarse_edge


def segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Return the distance of each of `points` (n, 3) mm to each of `segments` (k, 2, 3)
    mm, (n, k) mm."""
    a, ab = segments[:, 0], segments[:, 1] - segments[:, 0]  # (k, 3)
    ap = points[:, None, :] - a[None]  # (n, k, 3)
    t = np.clip(np.einsum("nkj,kj->nk", ap, ab) / np.einsum("kj,kj->k", ab, ab), 0.0, 1.0)
    return np.linalg.norm(ap - t[..., None] * ab[None], axis=2)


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
    return MeshJob(name, "bone", surface, max_edge, envelope, original, cortex).run()


def mesh_solid(
    name: str, kind: str, surface: trimesh.Trimesh, max_edge: float, envelope: float
) -> MeshedPart:
    """Return the closed solid `surface` (a plate, a screw) meshed in one region called
    `kind`, no edge longer than `max_edge` mm."""
    return MeshJob(name, kind, surface, max_edge, envelope).run()


def mesh_parts(jobs: list[MeshJob], workers: int | None = None) -> list[MeshedPart]:
    """Return the parts of `jobs`, in order.

    Those not in the cache are meshed first by `workers` processes side by side (default:
    one per core, at most 2: fTetWild keeps about one core busy per body), each a fresh
    ``python -m vsurgery.model.parts`` that meshes one body into the cache; then every
    part is read from the cache (or meshed here, if the cache cannot be written).
    """
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    todo = [job for job in jobs if not job.cached]
    if workers > 1 and len(todo) > 1:
        # Largest first, so that the workers finish together.
        todo.sort(key=lambda job: -len(job.surface.faces))
        _mesh_in_workers(todo, workers)
    return [job.run() for job in jobs]


def _mesh_in_workers(jobs: list[MeshJob], workers: int) -> None:
    """Mesh `jobs` into the cache in up to `workers` child processes at a time."""
    waiting = list(jobs)
    running: list[tuple[MeshJob, subprocess.Popen, Any]] = []
    try:
        while waiting or running:
            while waiting and len(running) < workers:
                job = waiting.pop(0)
                # What the child says goes to a file: a full pipe would stall it.
                log = tempfile.TemporaryFile()  # noqa: SIM115 (closed when the child ends)
                child = subprocess.Popen(
                    [sys.executable, "-m", "vsurgery.model.parts"],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.DEVNULL,
                    stderr=log,
                )
                child.stdin.write(pickle.dumps(job))
                child.stdin.close()
                running.append((job, child, log))
            # Wait for whichever finishes first.
            while all(c.poll() is None for _, c, _ in running):
                time.sleep(0.05)
            for entry in list(running):
                job, child, log = entry
                if child.poll() is None:
                    continue
                running.remove(entry)
                log.seek(0)
                error = log.read().decode(errors="replace").strip()
                log.close()
                if child.returncode != 0:
                    last = error.splitlines()[-1] if error else f"exit {child.returncode}"
                    raise ModelError(f"{job.name}: meshing failed: {last}")
    finally:
        for _, child, log in running:
            child.kill()
            child.wait()
            log.close()


def _worker() -> int:
    """Mesh the pickled `MeshJob` on standard input into the cache (``python -m``)."""
    job = pickle.loads(sys.stdin.buffer.read())
    try:
        job.run()
    except VSurgeryError as exc:
        print(f"{exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(_worker())
