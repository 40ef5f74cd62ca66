"""Check imported bone surfaces and repair what can be repaired safely, saying so.

Each bone's surface (`check_surface`) must be readable, non-empty and finite; duplicate
vertices are merged; degenerate and repeated faces are removed, loose specks dropped,
small holes closed and the winding made consistent and outward, each with a note in the
log; what cannot be repaired without guessing (a large hole, an edge shared by three
faces, a surface in the wrong units) is refused with an `AnatomyError` that says what and
where, and how to fix it. Across bones (`check_overlaps`), two bones that interpenetrate
by more than a tolerance are refused, less is a warning. `checked_anatomy` runs both and
builds the `Anatomy`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from itertools import combinations
from typing import Any, Literal

import numpy as np
import trimesh

from vsurgery.anatomy.frame import AnatomicalFrame, Side
from vsurgery.anatomy.model import Anatomy, JointSettings, Note
from vsurgery.anatomy.repair import (
    boundary_loops,
    edge_keys,
    fill_holes,
    keep_largest_piece,
    orient_outward,
)
from vsurgery.errors import AnatomyError, InputError
from vsurgery.geometry.collision import Collider, intersects, overlap_depth
from vsurgery.plugins.types import Region

Units = Literal["mm", "m"]


@dataclass(frozen=True, kw_only=True)
class ImportSettings:
    """The settings of an import: the input's units and the limits of its checks.

    units : the unit of the input's coordinates, "mm" or "m" (converted to mm).
    max_hole_rim_mm : holes whose rim is at most this long are closed; larger are refused.
    max_overlap_mm : bones interpenetrating deeper than this are refused (less: a warning).
    min_volume_mm3 : a bone smaller than this is taken as given in metres and refused.
    max_loose_fraction : loose pieces beyond the main one may hold at most this fraction of
        the faces; more means the file holds several bones (refused).
    """

    units: Units = "mm"
    max_hole_rim_mm: float = 10.0
    max_overlap_mm: float = 0.5
    min_volume_mm3: float = 1.0
    max_loose_fraction: float = 0.05

    def __post_init__(self) -> None:
        if self.units not in ("mm", "m"):
            raise InputError(f"units {self.units!r}: expected 'mm' or 'm'")


def check_surface(
    name: str, mesh: trimesh.Trimesh | None, source: str, settings: ImportSettings
) -> tuple[trimesh.Trimesh, list[Note]]:
    """Return bone `name`'s surface from `source` checked and repaired, with the notes.

    Raises `AnatomyError` for an empty, non-finite, non-manifold, largely open or
    metre-scaled surface, naming `source`.
    """
    where = f"{name} ({source})"
    notes: list[Note] = []

    def note(kind: str, message: str) -> None:
        if message:
            notes.append(Note(kind, message, name))

    if mesh is None or len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise AnatomyError(f"{where}: the file holds no triangles (empty or not a surface)")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    if not np.all(np.isfinite(vertices)):
        bad = np.flatnonzero(~np.isfinite(vertices).all(axis=1))
        x, y, z = vertices[bad[0]]
        raise AnatomyError(
            f"{where}: vertex {bad[0]} (counted from 0, in the file's order) is at ({x:g}, "
            f"{y:g}, {z:g}), not a finite point (vertices not finite: {len(bad)} of "
            f"{len(vertices)})"
        )
    if settings.units == "m":
        vertices = vertices * 1000.0
        note("info", "coordinates converted from metres to mm (--units m)")
    mesh = trimesh.Trimesh(vertices=vertices, faces=np.asarray(mesh.faces), process=False)
    before = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) < before and not source.lower().endswith(".stl"):
        # STL stores every triangle's corners apart: merging them is reading it, not repair.
        note("repair", f"merged {before - len(mesh.vertices)} duplicate vertices")

    faces = np.asarray(mesh.faces)
    degenerate = ~mesh.nondegenerate_faces(height=1e-9)
    unique = np.zeros(len(faces), dtype=bool)
    ordered = np.sort(faces.astype(np.int64), axis=1)
    span = int(ordered.max(initial=0)) + 1
    key = (ordered[:, 0] * span + ordered[:, 1]) * span + ordered[:, 2]  # < 2^63 to 2M vertices
    unique[np.unique(key, return_index=True)[1]] = True
    drop = degenerate | ~unique
    if drop.any():
        mesh.update_faces(~drop)
        mesh.remove_unreferenced_vertices()
        note(
            "repair",
            f"removed {int(degenerate.sum())} degenerate and {int((~unique & ~degenerate).sum())} "
            "repeated face(s)",
        )

    total = len(mesh.faces)
    mesh, done = keep_largest_piece(mesh)
    if done:
        if 1.0 - len(mesh.faces) / total > settings.max_loose_fraction:
            raise AnatomyError(
                f"{where}: the surface is in several large pieces ({done}); one file must hold "
                "one bone: split it or map each piece to its bone"
            )
        note("repair", done)

    _, first, counts = np.unique(edge_keys(mesh.edges), return_index=True, return_counts=True)
    if np.any(counts > 2):
        edge = np.asarray(mesh.edges)[first[np.argmax(counts > 2)]]
        x, y, z = np.asarray(mesh.vertices)[edge].mean(axis=0)
        raise AnatomyError(
            f"{where}: the surface is not manifold: {int((counts > 2).sum())} edge(s) are "
            f"shared by more than two faces, the first at ({x:.1f}, {y:.1f}, {z:.1f}) mm "
            "(parts touching along an edge, as a voxel export can leave them); re-export "
            "it as one closed surface"
        )
    if np.any(counts == 1):
        mesh, done = fill_holes(mesh, settings.max_hole_rim_mm)
        note("repair", done)
        rims = boundary_loops(mesh)
        if rims:
            rim = max(rims, key=len)
            centre = np.asarray(mesh.vertices)[rim].mean(axis=0)
            raise AnatomyError(
                f"{where}: the surface is open: {len(rims)} hole(s) with rims over "
                f"{settings.max_hole_rim_mm:g} mm, the largest around "
                f"({centre[0]:.1f}, {centre[1]:.1f}, {centre[2]:.1f}) mm; close it in the "
                "segmentation tool (or raise max_hole_rim_mm)"
            )
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        if not mesh.is_winding_consistent:
            raise AnatomyError(f"{where}: the faces' winding cannot be made consistent")
        note("repair", "made the faces' winding consistent")
    mesh, done = orient_outward(mesh)
    note("repair", done)

    volume = float(mesh.volume)
    if volume < settings.min_volume_mm3:
        hint = (
            "it looks like metres: give --units m (units='m') to convert"
            if settings.units == "mm"
            else "even in metres it is too small to be a bone"
        )
        raise AnatomyError(
            f"{where}: the bone's volume is {volume:.3g} mm^3, under "
            f"{settings.min_volume_mm3:g} mm^3; {hint}"
        )
    if not mesh.is_volume:
        raise AnatomyError(f"{where}: the surface does not bound a volume after repair")
    return mesh, notes


def check_overlaps(meshes: Mapping[str, trimesh.Trimesh], settings: ImportSettings) -> list[Note]:
    """Return warnings for bones that interpenetrate slightly; raise `AnatomyError` for
    any pair deeper than `settings.max_overlap_mm`, or one inside the other (the depth
    of the solid they share: `vsurgery.geometry.collision.overlap_depth`)."""
    colliders = {name: Collider(mesh, name) for name, mesh in meshes.items()}
    notes, refused = [], []
    for a, b in combinations(meshes, 2):
        depth = overlap_depth(colliders[a], colliders[b], settings.max_overlap_mm)
        if depth > settings.max_overlap_mm:
            inner, outer = sorted((a, b), key=lambda name: meshes[name].volume)
            inside = intersects(colliders[a], colliders[b])
            inside = "" if inside else f" (the {inner} lies wholly inside the {outer})"
            refused.append(f"{a} and {b} by {depth:.2f} mm{inside}")
        elif depth > 0:
            notes.append(Note("warning", f"overlaps {b} by {depth:.2f} mm (within tolerance)", a))
    if refused:
        raise AnatomyError(
            f"bones overlap beyond {settings.max_overlap_mm:g} mm: {'; '.join(refused)}; "
            "fix the segmentation (or raise max_overlap_mm)"
        )
    return notes


def checked_anatomy(
    surfaces: Mapping[str, tuple[trimesh.Trimesh | None, str]],
    *,
    settings: ImportSettings | None = None,
    side: Side | None = None,
    frame: AnatomicalFrame | None = None,
    joint_settings: JointSettings | None = None,
    metadata: Mapping[str, Any] | None = None,
    log: Iterable[Note] = (),
    require: Iterable[str] = (),
    points: Mapping[str, Mapping[str, np.ndarray]] | None = None,
    region: Region | None = None,
) -> Anatomy:
    """Return the anatomy of `surfaces` (bone name to (mesh, where it came from)) after
    the checks, with every note in its log. `require` names bones that must be present;
    `frame` (else read by the region), `points` (extra landmarks) and `region` go to
    `Anatomy.from_surfaces`."""
    settings = settings or ImportSettings()
    notes = list(log)
    meshes = {}
    for name, (mesh, source) in surfaces.items():
        meshes[name], found = check_surface(name, mesh, source, settings)
        notes.extend(found)
    missing = [n for n in require if n not in meshes]
    if missing:
        raise AnatomyError(
            f"bones missing for what was asked: {', '.join(missing)}; found {', '.join(meshes)}"
        )
    notes.extend(check_overlaps(meshes, settings))
    return Anatomy.from_surfaces(
        meshes,
        side=side,
        frame=frame,
        points=points,
        joint_settings=joint_settings or JointSettings(),
        metadata={**(metadata or {}), "units": "mm", "input_units": settings.units},
        log=notes,
        region=region,
    )
