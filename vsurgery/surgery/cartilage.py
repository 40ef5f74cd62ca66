"""Cartilage layers: a solid shell on each bone's joint surface, facing the other bone.

On each joint of an anatomy, each bone's joint-surface patch (`vsurgery.anatomy.Joint`) is
extruded along the bone's outward vertex normals into a closed solid of the layer's
thickness: the bottom is the bone's own surface (the layer is bonded to it), the top faces
the other bone's layer, and walls close the rim. The FE model meshes these layers (a
prism per base triangle: `CartilageLayer.base`, `directions` and `thickness` give them
directly).

The joint patch is made of whole triangles of the bone, so its edge is a sawtooth that
follows them (teeth of half an edge, poor wedges at the rim). The layer's edge is instead
the level line of the patch's indicator smoothed over `EDGE_SMOOTHING_MM` of the bone's
surface, cut through the bone's triangles (`vsurgery.geometry.patches`): a smooth outline,
its vertices on the bone's edges, so the base still lies on the bone. A reamer or a cutting
plane cuts a layer the same way, along the line where the tool meets it.

Thickness (`CartilageSpec`):
- ``fixed``: the reference study's mean values, 0.8 mm at the radiocarpal (and ulnocarpal)
  joints and 0.7 mm elsewhere (Faudot et al.);
- ``gap-adaptive``: each side takes half the local gap (the joint space is shared between
  the two layers, which then meet), within [minimum, maximum].

A fixed layer thicker than half the local gap overlaps the other side's layer; the overlap
is reported (`CartilageLayer.overlap_fraction`), not hidden.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from vsurgery.errors import InputError
from vsurgery.geometry.patches import (
    Cut,
    cut_below,
    diffused,
    relaxed_boundary,
    smoothed_indicator,
)

FIXED = "fixed"
GAP_ADAPTIVE = "gap-adaptive"
#: Joints whose cartilage the reference study makes 0.8 mm thick; the others get 0.7 mm.
FOREARM_JOINTS = ("radiocarpal", "ulnocarpal")
#: Joint kinds that carry articular cartilage (intermetacarpal contacts do not).
CARTILAGE_JOINTS = ("radiocarpal", "ulnocarpal", "midcarpal", "intercarpal", "carpometacarpal")
#: A layer's edge is the joint patch's outline smoothed over this length of the bone's
#: surface, mm: about two of the shipped wrist's edge lengths (0.5 to 0.7 mm), enough to
#: take out the triangles' teeth without changing the patch's shape.
EDGE_SMOOTHING_MM = 1.0


@dataclass(frozen=True)
class CartilageSpec:
    """How thick the cartilage layers are (mm).

    `mode` is ``fixed`` (`radiocarpal` mm at joints with the radius or ulna, `intercarpal`
    mm elsewhere) or ``gap-adaptive`` (half the local gap, clipped to [`minimum`,
    `maximum`]). `kinds` lists the joint kinds that get cartilage.
    """

    mode: str = FIXED
    radiocarpal: float = 0.8
    intercarpal: float = 0.7
    minimum: float = 0.3
    maximum: float = 1.2
    kinds: tuple[str, ...] = CARTILAGE_JOINTS

    def __post_init__(self) -> None:
        if self.mode not in (FIXED, GAP_ADAPTIVE):
            raise InputError(
                f"cartilage: mode {self.mode!r}; expected {FIXED!r} or {GAP_ADAPTIVE!r}"
            )
        values = (self.radiocarpal, self.intercarpal, self.minimum, self.maximum)
        if not all(0.0 < v <= 5.0 for v in values) or self.minimum > self.maximum:
            raise InputError(
                "cartilage: thicknesses must lie in (0, 5] mm with minimum <= maximum; got "
                f"radiocarpal {self.radiocarpal}, intercarpal {self.intercarpal}, "
                f"minimum {self.minimum}, maximum {self.maximum}"
            )

    @classmethod
    def from_dict(cls, table: dict) -> CartilageSpec:
        """Return the spec from a plan's ``[cartilage]`` table (unknown keys refused)."""
        known = {"mode", "radiocarpal", "intercarpal", "minimum", "maximum", "kinds"}
        unknown = sorted(set(table) - known)
        if unknown:
            raise InputError(f"cartilage: unknown key(s) {unknown}; known: {sorted(known)}")
        if "kinds" in table:
            table = {**table, "kinds": tuple(table["kinds"])}
        return cls(**table)

    def thickness(self, kind: str, gap: np.ndarray) -> np.ndarray:
        """Return the layer thickness (mm) at points of a joint of `kind` with local `gap`
        (mm) across the joint."""
        if self.mode == GAP_ADAPTIVE:
            return np.clip(0.5 * np.asarray(gap), self.minimum, self.maximum)
        value = self.radiocarpal if kind in FOREARM_JOINTS else self.intercarpal
        return np.full(np.shape(gap), value)


@dataclass(frozen=True)
class CartilageLayer:
    """The cartilage of one bone at one joint.

    mesh : the closed solid (mm), bottom on the bone, top facing `facing`.
    base : the open patch of the bone's surface the layer is bonded to (mm).
    thickness : (n,) float, mm - the layer's thickness at each vertex of `base`.
    overlap_fraction : the share of the base's area where this layer and the other side's
        (at the thickness the spec gives it) together exceed the local gap: there the two
        layers interpenetrate.
    normals : (n, 3) float - the unit directions `base` was extruded along (the bone's
        outward normals): the top is ``base.vertices + normals * thickness``. None for a
        layer built without them (`directions` then takes the base's own vertex normals).
    """

    joint: str
    kind: str
    bone: str
    facing: str
    mesh: trimesh.Trimesh
    base: trimesh.Trimesh
    thickness: np.ndarray
    overlap_fraction: float
    normals: np.ndarray | None = None

    @property
    def directions(self) -> np.ndarray:
        """The unit extrusion directions at the base's vertices, (n, 3)."""
        if self.normals is None:
            return np.asarray(self.base.vertex_normals)
        return self.normals

    @property
    def top(self) -> np.ndarray:
        """The top surface's vertices, (n, 3) mm: each base vertex moved along its
        direction by the thickness (a prism per base triangle between them)."""
        return np.asarray(self.base.vertices) + self.directions * self.thickness[:, None]

    @property
    def volume(self) -> float:
        """The layer's volume, mm^3."""
        return float(self.mesh.volume)

    @property
    def area(self) -> float:
        """The area of the bonded surface, mm^2."""
        return float(self.base.area)

    @property
    def mean_thickness(self) -> float:
        """The area-weighted mean of the thickness over the bonded surface, mm (the
        nominal thickness; the volume differs from area x thickness by the curvature)."""
        per_face = self.thickness[np.asarray(self.base.faces)].mean(axis=1)
        return float(np.sum(per_face * self.base.area_faces) / self.area)

    def moved(self, transform: np.ndarray) -> CartilageLayer:
        """Return the layer moved rigidly with its bone by `transform` (4, 4)."""
        rotation = np.asarray(transform)[:3, :3]
        return replace(
            self,
            mesh=self.mesh.copy().apply_transform(transform),
            base=self.base.copy().apply_transform(transform),
            normals=None if self.normals is None else self.normals @ rotation.T,
        )

    def cut_away(self, removed: Callable[[np.ndarray], np.ndarray]) -> CartilageLayer | None:
        """Return the layer without the part a tool takes (None if it takes it all).

        `removed(points)` (n, 3) mm returns a field (n,), positive inside what is removed
        (a reamer's signed distance, the height beyond a cutting plane). The base is cut
        along the line where the tool meets the layer, keeping the part where both the base
        and the top above it lie outside the tool, so that no prism enters the tool's space.
        Where a vertex moved onto the cutting line (`vsurgery.geometry.patches.SNAP`) or
        a cut through a curved tool would still lie inside it, the line is drawn again
        that much further out. The solid is the cut base extruded again.
        """
        base, top = np.asarray(self.base.vertices), self.top
        field = np.maximum(removed(base), removed(top))
        if np.all(field <= 0.0):
            return self
        faces = np.asarray(self.base.faces)
        margin = np.zeros(len(base))
        for _ in range(4):
            cut = _cleaned(cut_below(base, faces, field + margin))
            if cut is None:
                return None
            directions, thickness = cut.carry(self.directions), cut.carry(self.thickness)
            directions /= np.linalg.norm(directions, axis=1, keepdims=True)
            tops = cut.vertices + directions * thickness[:, None]
            depth = np.maximum(removed(cut.vertices), removed(tops))
            inside = depth > 0.0
            if not inside.any():
                break
            np.maximum.at(margin, cut.parents[inside].ravel(), np.repeat(depth[inside], 2) * 1.5)
        return _extruded(self, cut, directions, thickness)

    def summary(self) -> dict:
        """Return the layer's figures for reports: joint, bones, volume, area, thickness."""
        return {
            "joint": self.joint,
            "kind": self.kind,
            "bone": self.bone,
            "facing": self.facing,
            "volume_mm3": round(self.volume, 2),
            "area_mm2": round(self.area, 2),
            "mean_thickness_mm": round(self.mean_thickness, 3),
            "overlap_fraction": round(self.overlap_fraction, 3),
        }


def cartilage_layers(anatomy, spec: CartilageSpec) -> tuple[CartilageLayer, ...]:
    """Return the cartilage layers of every joint of `anatomy` whose kind `spec` covers,
    one per bone of each joint."""
    layers = []
    normals: dict[str, np.ndarray] = {}
    for joint in anatomy.joints:
        if joint.kind not in spec.kinds:
            continue
        for surface in joint.surfaces:
            mesh = anatomy.bone(surface.bone).mesh
            if surface.bone not in normals:
                # The bone's normals smoothed as the edge is: a faceted bone's own vertex
                # normals scatter by several degrees from one vertex to the next, which
                # would skew the prisms and tooth the top's rim.
                normals[surface.bone] = diffused(
                    mesh, np.asarray(mesh.vertex_normals), EDGE_SMOOTHING_MM
                )
            other = joint.other(surface.bone)
            layer = _layer(mesh, normals[surface.bone], surface, joint, other, spec)
            if layer is not None:
                layers.append(layer)
    return tuple(layers)


def _layer(
    bone_mesh, bone_normals, surface, joint, other: str, spec: CartilageSpec
) -> CartilageLayer | None:
    faces = np.asarray(surface.faces)
    indicator = smoothed_indicator(bone_mesh, faces, EDGE_SMOOTHING_MM)
    # Only the faces near the patch can hold its smoothed outline.
    region = np.asarray(bone_mesh.faces)[indicator[bone_mesh.faces].max(axis=1) > 0.05]
    cut = _cleaned(cut_below(bone_mesh.vertices, region, 0.5 - indicator))
    if cut is None:
        return None
    used, local = np.unique(region, return_inverse=True)
    near = trimesh.Trimesh(bone_mesh.vertices[used], local.reshape(-1, 3), process=False)
    cut = replace(cut, vertices=relaxed_boundary(cut.vertices, cut.faces, near))
    normals = cut.carry(bone_normals)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    gap = cut.carry(_vertex_gap(bone_mesh, faces, np.asarray(surface.gap), cut.parents))
    thickness = spec.thickness(joint.kind, gap)
    # The other side's layer, at the thickness the spec gives it, shares the same gap.
    overlap = (thickness + spec.thickness(joint.kind, gap)) > gap
    base = trimesh.Trimesh(vertices=cut.vertices, faces=cut.faces, process=False)
    face_overlap = overlap[cut.faces].mean(axis=1)
    return CartilageLayer(
        joint=joint.name,
        kind=joint.kind,
        bone=surface.bone,
        facing=other,
        mesh=extrude_shell(cut.vertices, cut.faces, normals, thickness),
        base=base,
        thickness=thickness,
        overlap_fraction=float(np.sum(face_overlap * base.area_faces) / base.area),
        normals=normals,
    )


def _extruded(layer: CartilageLayer, cut: Cut, normals, thickness) -> CartilageLayer:
    """Return `layer` on the base `cut` (of its base), extruded along `normals`."""
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    return replace(
        layer,
        mesh=extrude_shell(cut.vertices, cut.faces, normals, thickness),
        base=trimesh.Trimesh(vertices=cut.vertices, faces=cut.faces, process=False),
        thickness=thickness,
        normals=normals,
    )


def _vertex_gap(
    mesh: trimesh.Trimesh, faces: np.ndarray, gap: np.ndarray, at: np.ndarray
) -> np.ndarray:
    """Return the joint gap (mm) at the vertices `at` (indices) of `mesh`, in an (n,)
    array whose other entries are not filled in: the mean over a vertex's patch faces, and
    off the patch that of the nearest patch vertex (the smoothed outline reaches a little
    beyond the patch)."""
    corners = np.asarray(mesh.faces)[faces].ravel()
    n = len(mesh.vertices)
    count = np.bincount(corners, minlength=n)
    value = np.bincount(corners, np.repeat(gap, 3), minlength=n) / np.maximum(count, 1)
    vertices = np.asarray(mesh.vertices)
    off = np.unique(at)
    off = off[count[off] == 0]
    on = np.unique(corners)
    _, nearest = cKDTree(vertices[on]).query(vertices[off])
    value[off] = value[on][nearest]
    return value


def _cleaned(cut: Cut) -> Cut | None:
    """Return `cut` without what cannot be extruded into a manifold solid (`_clean_patch`),
    or None if nothing is left."""
    if not len(cut.faces):
        return None
    patch = trimesh.Trimesh(vertices=cut.vertices, faces=cut.faces, process=False)
    keep = _clean_patch(patch, np.arange(len(cut.faces)))
    if not len(keep):
        return None
    used, local = np.unique(cut.faces[keep], return_inverse=True)
    return Cut(
        vertices=cut.vertices[used],
        faces=local.reshape(-1, 3),
        parents=cut.parents[used],
        weights=cut.weights[used],
    )


def _clean_patch(mesh: trimesh.Trimesh, faces: np.ndarray, min_faces: int = 8) -> np.ndarray:
    """Return the patch `faces` without what cannot be extruded into a manifold solid:
    faces hanging on by one edge or less (repeatedly), faces that meet the rest only at a
    vertex, and components of fewer than `min_faces` faces."""
    faces = np.unique(faces)
    adjacency = np.asarray(mesh.face_adjacency)
    for _ in range(10):
        inside = np.zeros(len(mesh.faces), dtype=bool)
        inside[faces] = True
        both = adjacency[inside[adjacency[:, 0]] & inside[adjacency[:, 1]]]
        neighbours = np.bincount(both.ravel(), minlength=len(mesh.faces))[faces]
        bowtie = _bowtie_faces(mesh.faces[faces])
        keep = (neighbours >= 2) & ~bowtie
        if keep.all():
            break
        faces = faces[keep]
    if len(faces) == 0:
        return faces
    inside = np.zeros(len(mesh.faces), dtype=bool)
    inside[faces] = True
    both = adjacency[inside[adjacency[:, 0]] & inside[adjacency[:, 1]]]
    components = trimesh.graph.connected_components(both, nodes=faces, min_len=min_faces)
    return np.sort(np.concatenate(components)) if components else faces[:0]


def _bowtie_faces(faces: np.ndarray) -> np.ndarray:
    """Return which faces touch a vertex where the patch's boundary passes twice (the patch
    is pinched there), (k,) bool."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = unique[counts == 1]
    passes = np.bincount(boundary.ravel(), minlength=faces.max() + 1)
    pinched = passes > 2
    return pinched[faces].any(axis=1)


def extrude_shell(
    vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, thickness: np.ndarray
) -> trimesh.Trimesh:
    """Return the closed solid between an open surface patch (`vertices` (n, 3) mm, `faces`
    (m, 3) outward-wound) and its offset along unit `normals` (n, 3) by `thickness` (n,)
    mm: bottom (reversed patch), top (offset patch) and walls along the rim."""
    n = len(vertices)
    top = vertices + normals * np.asarray(thickness)[:, None]
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    key = np.sort(edges, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    rim = edges[counts[inverse.ravel()] == 1]  # boundary edges, in their face's winding
    a, b = rim[:, 0], rim[:, 1]
    walls = np.concatenate([np.column_stack([a, b, b + n]), np.column_stack([a, b + n, a + n])])
    return trimesh.Trimesh(
        vertices=np.vstack([vertices, top]),
        faces=np.vstack([faces[:, ::-1], faces + n, walls]),
        process=False,
    )


def layers_summary(layers: Iterable[CartilageLayer]) -> list[dict]:
    """Return per joint: the volume of its cartilage, and each layer's volume, area, mean
    thickness and overlap (for construct.json)."""
    by_joint: dict[str, list[CartilageLayer]] = {}
    for layer in layers:
        by_joint.setdefault(layer.joint, []).append(layer)
    return [
        {
            "joint": joint,
            "kind": group[0].kind,
            "volume_mm3": round(sum(layer.volume for layer in group), 2),
            "layers": [layer.summary() for layer in group],
        }
        for joint, group in by_joint.items()
    ]
