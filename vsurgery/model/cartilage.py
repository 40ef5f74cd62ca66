"""Cartilage layers as quadratic wedges (C3D15) on a meshed bone's own surface.

Each `vsurgery.surgery.state.cartilage.CartilageLayer` of a construct covers a patch of its bone.
The FE layer is extruded from the faces of the meshed bone's boundary that lie on that patch
(a face belongs to it when its centre lies within `ON_PATCH_MM` of the layer's base and it
faces the same way), along the layer's own smoothed directions and by its thickness, both
interpolated at each surface node from the base. The bottom nodes *are* the bone's surface
nodes (corners and mid-sides), so the layer is bonded to its bone with no tie; `layers`
rows of wedges go through the thickness, each row a quadratic wedge per face (corner
columns get a node at every half level, the mid-side nodes of the faces at every level).

A face lies in one layer only (the nearest base, where two patches of one bone meet), and
the layers of one bone share only the bone's nodes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import trimesh

from vsurgery.errors import ModelError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.fe.meshes import element_volumes
from vsurgery.geometry.collision import closest_points, signed_distance
from vsurgery.model.parts import ON_PATCH_MM, MeshedPart
from vsurgery.model.quality import DEGENERATE, element_jacobians
from vsurgery.surgery.state.cartilage import CartilageLayer

C3D15 = ELEMENT_TYPES["C3D15"]
#: A boundary face of the meshed bone is on a layer's patch when its centre lies within
#: `ON_PATCH_MM` of the layer's base and its normal within this angle of the layer's
#: direction there, deg.
FACING_DEG = 60.0
#: The space left between the tops of a joint's two layers at least, mm.
CLEARANCE_MM = 0.05
#: Rounds of leaving out faces under folded wedges before giving up.
FOLD_ROUNDS = 4


@dataclass(frozen=True, eq=False)
class CartilageMesh:
    """One cartilage layer meshed on its bone.

    name : ``{bone}-cartilage-{facing}`` (``lunate-cartilage-radius``)
    layer : the construct's layer it meshes
    nodes : (n, 3) float, mm, the layer's own nodes (not the bone's)
    elements : (m, 15) int, C3D15 connectivity: values below `len(bone.nodes)` are the
        bone part's nodes, the others `len(bone.nodes) + i` the i-th of `nodes`
    top : (t,) int, the wedges (row indices of `elements`) whose face S2 is the layer's top
    base_faces : (t,) int, the bone part's boundary faces the layer stands on
    thickness : (t,) float, mm, each wedge column's mean thickness
    face_area : (t,) float, mm^2, the area of each bone face it stands on
    dropped_faces : faces of the patch left out because their wedges would fold
    trimmed_nodes : surface nodes where the space to the facing bone's mesh thinned it
    columns : (s,) int, the bone's surface nodes the layer stands on (its node columns)
    column_tops : (s,) int, index into `nodes` of each column's top node
    column_thickness : (s,) float, mm, each column's thickness
    """

    name: str
    layer: CartilageLayer
    nodes: np.ndarray
    elements: np.ndarray
    top: np.ndarray
    base_faces: np.ndarray
    thickness: np.ndarray
    face_area: np.ndarray
    dropped_faces: int = 0
    trimmed_nodes: int = 0
    columns: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    column_tops: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    column_thickness: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def area(self) -> float:
        """The bonded area, mm^2 (the bone faces it stands on)."""
        return float(self.face_area.sum())

    @property
    def mean_thickness(self) -> float:
        """The area-weighted mean thickness, mm."""
        return float(np.sum(self.thickness * self.face_area) / self.area)

    def volume(self, bone: MeshedPart) -> float:
        """The layer's meshed volume, mm^3."""
        nodes = np.vstack([bone.nodes, self.nodes])
        return float(element_volumes(nodes, self.elements, C3D15).sum())


def assign_faces(bone: MeshedPart, layers: Sequence[CartilageLayer]) -> list[np.ndarray]:
    """Return, per layer of `bone`, the bone's boundary faces (indices) it covers."""
    surface = bone.surface
    centres = np.asarray(surface.triangles_center)
    normals = np.asarray(surface.face_normals)
    best = np.full(len(centres), np.inf)
    owner = np.full(len(centres), -1)
    cosine = np.cos(np.radians(FACING_DEG))
    for k, layer in enumerate(layers):
        near = closest_points(layer.base, centres, ON_PATCH_MM)
        directions = _at(layer, layer.directions, near)
        facing = np.einsum("ij,ij->i", normals, directions) > cosine
        better = (near.distance < ON_PATCH_MM) & facing & (near.distance < best)
        best[better] = near.distance[better]
        owner[better] = k
    return [np.flatnonzero(owner == k) for k in range(len(layers))]


def _at(layer: CartilageLayer, values: np.ndarray, near) -> np.ndarray:
    """Interpolate per-vertex `values` of the layer's base at its closest points `near`."""
    base = layer.base
    triangles = np.asarray(base.faces)[near.triangle]
    with np.errstate(divide="ignore", invalid="ignore"):
        weights = trimesh.triangles.points_to_barycentric(
            np.asarray(base.triangles)[near.triangle], near.points
        )
    weights = np.nan_to_num(np.clip(weights, 0.0, 1.0), nan=1.0 / 3.0)
    weights /= weights.sum(axis=1, keepdims=True)
    values = np.asarray(values)
    if values.ndim == 1:
        return np.einsum("ij,ij->i", weights, values[triangles])
    return np.einsum("ij,ijk->ik", weights, values[triangles])


def _wedges(
    bone: MeshedPart,
    layer: CartilageLayer,
    faces: np.ndarray,
    rows: int,
    facing: trimesh.Trimesh | None,
    limit: Mapping[int, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
    """Return (the layer's own nodes (n, 3) mm, C3D15 connectivity (rows * f, 15), the
    thickness at each surface node (s,) mm, each face's surface nodes (f, 6) as indices
    into those, how many nodes the facing bone's mesh thinned, the surface nodes (s,) as
    the bone's node indices, and the layer's own index of the top node over each (s,)) of
    the wedges on `faces`, row after row from the bone up. `limit` caps the thickness at
    surface nodes (by the bone's node index), mm."""
    face_nodes = bone.boundary_nodes[faces]  # (f, 6): corners, then mid-sides
    surface_nodes, local = np.unique(face_nodes, return_inverse=True)
    local = local.reshape(face_nodes.shape)
    points = bone.nodes[surface_nodes]
    near = closest_points(layer.base, points)
    directions = _node_normals(bone, face_nodes, local, len(surface_nodes))
    thickness = _at(layer, layer.thickness, near)
    trimmed = 0
    if facing is not None:
        room = _space_to(facing, points, directions)
        half = np.maximum(0.5 * (room - CLEARANCE_MM), 0.0)
        trimmed = int((half < thickness).sum())
        thickness = np.minimum(thickness, half)
    if limit:
        caps = np.array([limit.get(int(n), np.inf) for n in surface_nodes])
        thickness = np.minimum(thickness, np.maximum(caps, 0.0))
    # Node (s, j) lies at half level j of surface node s (j = 0 is the bone's own node).
    levels = 2 * rows
    columns = points[:, None, :] + (
        directions[:, None, :]
        * thickness[:, None, None]
        * (np.arange(1, levels + 1) / levels)[None, :, None]
    )
    n_bone = len(bone.nodes)

    def node(s: np.ndarray, j: int) -> np.ndarray:
        if j == 0:
            return surface_nodes[s]
        return n_bone + s * levels + (j - 1)

    c0, c1, c2, m01, m12, m20 = (local[:, i] for i in range(6))
    wedges = []
    for k in range(rows):
        low, mid, high = 2 * k, 2 * k + 1, 2 * k + 2
        wedges.append(
            np.column_stack(
                [
                    node(c0, low), node(c1, low), node(c2, low),
                    node(c0, high), node(c1, high), node(c2, high),
                    node(m01, low), node(m12, low), node(m20, low),
                    node(m01, high), node(m12, high), node(m20, high),
                    node(c0, mid), node(c1, mid), node(c2, mid),
                ]
            )
        )  # fmt: skip
    elements = np.vstack(wedges)
    # Keep only the layer nodes the wedges use (mid-side columns skip the odd levels).
    own = elements >= n_bone
    used, inverse = np.unique(elements[own], return_inverse=True)
    elements = elements.copy()
    elements[own] = n_bone + inverse
    top = np.searchsorted(used, n_bone + np.arange(len(surface_nodes)) * levels + levels - 1)
    return (
        columns.reshape(-1, 3)[used - n_bone],
        elements,
        thickness,
        local,
        trimmed,
        surface_nodes,
        top,
    )


def _space_to(surface: trimesh.Trimesh, points: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Return the distance from each of `points` along its direction to the closed
    `surface`, mm (infinite where the ray misses it, 0 inside it)."""
    room = np.full(len(points), np.inf)
    locations, rays, _ = surface.ray.intersects_location(points, directions, multiple_hits=False)
    if len(rays):
        room[rays] = np.einsum("ij,ij->i", locations - points[rays], directions[rays])
    # A node the facing bone's mesh already encloses (the two meshes overlap there) has none.
    room[signed_distance(surface, points) > 0.0] = 0.0
    return room


def _node_normals(
    bone: MeshedPart, face_nodes: np.ndarray, local: np.ndarray, count: int
) -> np.ndarray:
    """Return the unit extrusion direction at each of the `count` surface nodes of the
    faces `face_nodes` (f, 6) (`local`: their indices among those nodes): at a corner the
    area-weighted normal of the bone's boundary faces around it, at a mid-side node the
    mean of its edge's two corners'. The bone's own mesh sets them, not the finer surface
    the layer was cut on, so a wedge's sides follow its face and never fold over it."""
    corners = bone.nodes[face_nodes[:, :3]]
    weighted = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals = np.zeros((count, 3))
    for k in range(3):
        np.add.at(normals, local[:, k], weighted)
    # Mid-sides from their corners, whose normals are complete by now.
    for k, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        normals[local[:, 3 + k]] = normals[local[:, a]] / np.linalg.norm(
            normals[local[:, a]], axis=1, keepdims=True
        ) + normals[local[:, b]] / np.linalg.norm(normals[local[:, b]], axis=1, keepdims=True)
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def mesh_layer(
    bone: MeshedPart,
    layer: CartilageLayer,
    faces: np.ndarray,
    rows: int,
    facing: trimesh.Trimesh | None = None,
    limit: Mapping[int, float] | None = None,
) -> CartilageMesh | None:
    """Return `layer` meshed on the boundary `faces` of `bone` in `rows` rows of wedges
    through its thickness, or None if it covers no face.

    `facing` is the facing bone's meshed surface: at each node the layer is at most half
    the space to it along the extrusion less `CLEARANCE_MM` / 2, so that the two layers of
    a joint, each so limited, do not meet where the meshes bring the bones closer than the
    construct's surfaces are (by up to twice the meshing envelope); `trimmed_nodes` counts
    where it applied. `limit` caps the thickness at some of the bone's nodes, mm (where the
    other layer of the joint was found to meet this one: `separate`).

    Where the bone's faces turn sharply within the layer (a ridge seen by a coarse mesh),
    a wedge can fold (its Jacobian turning negative somewhere), and where the layer thins
    to nothing at one corner of a face it degenerates: the faces under such wedges are
    left out, in up to `FOLD_ROUNDS` rounds, and counted (`dropped_faces`).
    """
    name = f"{layer.bone}-cartilage-{layer.facing}"
    if rows < 1:
        raise ModelError(f"{name}: at least one row of wedges, got {rows}")
    faces = np.asarray(faces)
    dropped = 0
    for _ in range(FOLD_ROUNDS):
        if not len(faces):
            return None
        nodes, elements, thickness, local, trimmed, columns, tops = _wedges(
            bone, layer, faces, rows, facing, limit or {}
        )
        det = element_jacobians(np.vstack([bone.nodes, nodes]), elements, "C3D15")
        scaled = det.min(axis=1) / np.maximum(np.abs(det).max(axis=1), 1e-300)
        folded = (scaled <= DEGENERATE).reshape(rows, len(faces)).any(axis=0)
        if not folded.any():
            break
        faces, dropped = faces[~folded], dropped + int(folded.sum())
    else:
        raise ModelError(f"{name}: its wedges still fold after {FOLD_ROUNDS} rounds")
    top = np.arange((rows - 1) * len(faces), rows * len(faces))
    mean_thickness = thickness[local[:, :3]].mean(axis=1)
    area = np.asarray(bone.surface.area_faces)[faces]
    return CartilageMesh(
        name,
        layer,
        nodes,
        elements,
        top,
        faces,
        mean_thickness,
        area,
        dropped,
        trimmed,
        columns,
        tops,
        thickness,
    )


def _top_faces(part: MeshedPart, layer: CartilageMesh) -> np.ndarray:
    """(t, 6) node indices (the bone part's, then the layer's own after them) of the
    layer's top faces, corners then mid-sides."""
    return layer.elements[layer.top][:, list(C3D15.faces[1])]


#: The four flat triangles of a 6-node triangle (corners 0-2, mid-sides 3-5), as a solver
#: splits a quadratic face to find what lies below it.
_SPLIT = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])
#: Points of a 6-node triangle checked for overlap besides its nodes: the centres of its
#: four sub-triangles, as weights of its six nodes (shape functions there).
_SAMPLES = np.array(
    [
        [
            l0 * (2 * l0 - 1),
            l1 * (2 * l1 - 1),
            l2 * (2 * l2 - 1),
            4 * l0 * l1,
            4 * l1 * l2,
            4 * l2 * l0,
        ]
        for l0, l1, l2 in (
            (2 / 3, 1 / 6, 1 / 6),
            (1 / 6, 2 / 3, 1 / 6),
            (1 / 6, 1 / 6, 2 / 3),
            (1 / 3, 1 / 3, 1 / 3),
        )
    ]
)


def separate(
    a: tuple[MeshedPart, CartilageMesh],
    b: tuple[MeshedPart, CartilageMesh],
    relative: np.ndarray,
) -> tuple[dict[int, float], dict[int, float]]:
    """Return the thickness caps (by bone node, mm) that keep the tops of a joint's two
    layers `a` and `b` (each its bone's part and layer) `CLEARANCE_MM` apart, `relative`
    (4, 4) taking b's bone into a's frame as the load case's pose places them.

    Each layer's top is checked at its nodes and at points inside its quadratic faces
    against the other top split into flat triangles through its mid-side nodes (as a
    contact search sees it); where a point lies closer than the clearance, or beyond, the
    columns under it are lowered by half the shortfall. Empty when the layers clear."""
    caps: tuple[dict[int, float], dict[int, float]] = ({}, {})
    inverse = np.linalg.inv(relative)
    for (own, other, transform), cap in zip(
        ((a, b, relative), (b, a, inverse)), caps, strict=True
    ):
        part, layer = own
        o_part, o_layer = other
        nodes = np.vstack([part.nodes, layer.nodes])
        o_nodes = trimesh.transform_points(np.vstack([o_part.nodes, o_layer.nodes]), transform)
        o_faces = _top_faces(o_part, o_layer)[:, _SPLIT].reshape(-1, 3)
        surface = trimesh.Trimesh(o_nodes, o_faces, process=False)
        faces = _top_faces(part, layer)  # (t, 6)
        column_of = np.full(len(nodes), -1)
        column_of[len(part.nodes) + layer.column_tops] = np.arange(len(layer.columns))
        # Sample points: the top's nodes, then four points inside each face.
        points = np.vstack(
            [
                nodes[len(part.nodes) + layer.column_tops],
                np.einsum("sk,tkd->tsd", _SAMPLES, nodes[faces]).reshape(-1, 3),
            ]
        )
        under = (
            np.arange(len(layer.columns))[:, None],
            np.repeat(column_of[faces], len(_SAMPLES), axis=0),
        )
        near = closest_points(surface, points, 1.5)
        found = np.isfinite(near.distance)
        gap = np.full(len(points), np.inf)
        normals = np.asarray(surface.face_normals)[near.triangle[found]]
        gap[found] = np.einsum("ij,ij->i", points[found] - near.points[found], normals)
        need = np.zeros(len(layer.columns))
        for rows, shortfall in (
            (under[0], CLEARANCE_MM - gap[: len(layer.columns)]),
            (under[1], CLEARANCE_MM - gap[len(layer.columns) :]),
        ):
            lower = np.repeat(np.maximum(shortfall, 0.0)[:, None], rows.shape[1], axis=1)
            np.maximum.at(need, rows.ravel(), lower.ravel())
        short = need > 0.0
        lowered = np.maximum(layer.column_thickness[short] - 0.5 * need[short] - 1e-3, 0.0)
        cap.update(zip(layer.columns[short].tolist(), lowered.tolist(), strict=True))
    return caps
