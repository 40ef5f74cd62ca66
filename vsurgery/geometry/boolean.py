"""Boolean operations on closed surfaces, through manifold3d in double precision.

Every surgical cut, drill hole and reaming is a boolean here, so that a result is always a
closed, oriented 2-manifold (or a clear error), never a surface with slivers left open.
"""

from __future__ import annotations

from collections.abc import Iterable

import manifold3d
import numpy as np
import trimesh

from vsurgery.errors import VSurgeryError


class GeometryError(VSurgeryError):
    """A surface cannot take part in a boolean (not closed, not manifold, or empty result
    where a solid was expected)."""


def to_manifold(mesh: trimesh.Trimesh, name: str = "surface") -> manifold3d.Manifold:
    """Return `mesh` (closed, outward-oriented, mm) as a manifold3d solid.

    The solid is made once per mesh object and kept on it (vsurgery never changes a mesh
    in place: a cut bone is a new mesh). Raises `GeometryError` naming `name` when
    manifold3d refuses the mesh (open or non-manifold).
    """
    solid = getattr(mesh, "_vsurgery_solid", None)
    if solid is None:
        solid = _solid(mesh, name)
        mesh._vsurgery_solid = solid
    return solid


#: What manifold3d raises for a mesh it refuses: 4.x raises `ManifoldError`, 3.x returned
#: a solid whose `status()` says why (and has no such exception).
_REFUSED = getattr(manifold3d, "ManifoldError", ())


def _solid(mesh: trimesh.Trimesh, name: str) -> manifold3d.Manifold:
    # Copies: manifold3d refuses read-only arrays, and an anatomy's bones are read-only.
    surface = manifold3d.Mesh64(
        vert_properties=np.array(mesh.vertices, dtype=np.float64, order="C"),
        tri_verts=np.array(mesh.faces, dtype=np.uint32, order="C"),
    )
    try:
        solid = manifold3d.Manifold(surface)
    except _REFUSED as exc:
        raise GeometryError(_refused(name, str(exc))) from None
    status = solid.status()
    if status != manifold3d.Error.NoError:
        raise GeometryError(_refused(name, status.name))
    return solid


def _refused(name: str, why: str) -> str:
    return f"{name} is not a closed 2-manifold surface ({why}); repair it first"


def from_manifold(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    """Return a manifold3d solid as a trimesh surface (mm)."""
    mesh = solid.to_mesh64()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def difference(
    target: trimesh.Trimesh, tools: Iterable[trimesh.Trimesh], name: str = "target"
) -> trimesh.Trimesh:
    """Return `target` minus the union of `tools` (drill holes, reamers, cutting half-spaces)."""
    solid = to_manifold(target, name)
    cutters = [to_manifold(t, f"tool {i} on {name}") for i, t in enumerate(tools)]
    if cutters:
        solid = solid - manifold3d.Manifold.batch_boolean(cutters, manifold3d.OpType.Add)
    return from_manifold(solid)


def staged_difference(
    target: trimesh.Trimesh, stages: Iterable[Iterable[trimesh.Trimesh]], name: str = "target"
) -> tuple[trimesh.Trimesh, list[float]]:
    """Return `target` minus each stage's `tools` in turn (a reaming, then the drilling),
    and the volume each stage removed (mm^3), converting the surface only once each way."""
    solid = to_manifold(target, name)
    removed = []
    for index, tools in enumerate(stages):
        cutters = [
            to_manifold(t, f"tool {i} of stage {index} on {name}") for i, t in enumerate(tools)
        ]
        if not cutters:
            removed.append(0.0)
            continue
        cut = solid - manifold3d.Manifold.batch_boolean(cutters, manifold3d.OpType.Add)
        removed.append(float(solid.volume() - cut.volume()))
        solid = cut
    return from_manifold(solid), removed


def union(meshes: Iterable[trimesh.Trimesh], name: str = "union") -> trimesh.Trimesh:
    """Return the union of closed `meshes`."""
    solids = [to_manifold(m, f"{name} part {i}") for i, m in enumerate(meshes)]
    if not solids:
        raise GeometryError(f"{name}: nothing to unite")
    return from_manifold(manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add))


def intersection(
    a: trimesh.Trimesh, b: trimesh.Trimesh, name: str = "intersection"
) -> trimesh.Trimesh:
    """Return the common volume of closed surfaces `a` and `b` (possibly empty)."""
    return from_manifold(to_manifold(a, f"{name} first") ^ to_manifold(b, f"{name} second"))
