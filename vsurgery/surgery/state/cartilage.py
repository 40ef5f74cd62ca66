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
- ``gap-limited`` (the default, what modellers do): the reference study's mean values
  (below) where the joint space allows two layers of them, otherwise half the local space
  less `LAYER_CLEARANCE_MM`, so that the two layers across a joint never meet; where even
  `minimum` does not fit (the bones all but touch), the layer is cut away along a smooth
  line, as the reamers cut it. Where the space narrows obliquely, half the gap each side
  is not enough: the two layers are then thinned apart along their prisms, locally below
  `minimum` (to 0.14 mm on the shipped wrist). Each layer records where it was thinned
  and what was cut (`CartilageLayer.thinned_fraction`, `trimmed_area`);
- ``fixed``: the study's mean values everywhere, `CartilageSpec.thick` at the joints of
  the region's thick kinds (0.8 mm at a wrist's radiocarpal and ulnocarpal joints) and
  `CartilageSpec.thin` elsewhere (0.7 mm; Faudot et al.);
- ``gap-adaptive``: each side takes half the local gap (the joint space is shared between
  the two layers, which then meet), within [minimum, maximum].

The local gap at a base vertex is its distance to the facing bone (the joint's own gap map,
or measured anew where a bone has moved). A layer thicker than
half the local gap can reach into the facing layer or bone: `overlap_fractions` measures
that on the layers as they are (after a realignment has moved a bone, too), and the checks
report it, not hide it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from vsurgery.errors import InputError
from vsurgery.geometry.collision import closest_points, signed_distance
from vsurgery.geometry.patches import (
    Cut,
    cut_below,
    diffused,
    relaxed_boundary,
    smoothed_indicator,
)
from vsurgery.plugins.types import Region

GAP_LIMITED = "gap-limited"
FIXED = "fixed"
GAP_ADAPTIVE = "gap-adaptive"
MODES = (GAP_LIMITED, FIXED, GAP_ADAPTIVE)
#: A layer's edge is the joint patch's outline smoothed over this length of the bone's
#: surface, mm: about two of the shipped wrist's edge lengths (0.5 to 0.7 mm), enough to
#: take out the triangles' teeth without changing the patch's shape.
EDGE_SMOOTHING_MM = 1.0
#: What two gap-limited layers leave between them across a joint, mm: they do not touch,
#: so that a contact pair between them starts open, never overclosed.
LAYER_CLEARANCE_MM = 0.05
#: A layer thinner than the study's thickness by more than this is fitted to its joint
#: space (by the clearance alone, where the space holds two layers just, it is not), mm.
THINNED_MM = LAYER_CLEARANCE_MM
#: Rounds of thinning that part two gap-limited layers where they still meet, and the
#: points of each top face tested besides its corners (barycentric: the middle, the
#: edges' middles).
MAX_PARTING_ROUNDS = 4
#: The [cartilage] keys of older plans, by the key that replaced them: the two thicknesses
#: were named after the wrist's joints before the region said which joints are thick.
RENAMED_KEYS = {"radiocarpal": "thick", "intercarpal": "thin"}
_FACE_SAMPLES = np.array(
    [[1 / 3, 1 / 3, 1 / 3], [0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]]
)


@dataclass(frozen=True)
class CartilageSpec:
    """How thick the cartilage layers are (mm).

    `mode` is ``gap-limited`` (the study's thickness, `thick` mm at the joints of the
    kinds `thick_kinds` (a wrist's with the radius or ulna) and `thin` mm elsewhere,
    limited to half the local gap less `LAYER_CLEARANCE_MM`; bare bone where that is
    under `minimum`), ``fixed`` (the study's thickness everywhere) or ``gap-adaptive``
    (half the local gap, clipped to [`minimum`, `maximum`]). `kinds` lists the joint kinds
    that get cartilage. Either list None: the anatomy's region's
    (`Region.cartilage_joints`, `Region.thick_cartilage_joints`; `for_region`).
    """

    mode: str = GAP_LIMITED
    thick: float = 0.8
    thin: float = 0.7
    minimum: float = 0.3
    maximum: float = 1.2
    kinds: tuple[str, ...] | None = None
    thick_kinds: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError(
                f"cartilage: mode {self.mode!r}; expected one of {', '.join(map(repr, MODES))}"
            )
        values = (self.thick, self.thin, self.minimum, self.maximum)
        if not all(0.0 < v <= 5.0 for v in values) or self.minimum > self.maximum:
            raise InputError(
                "cartilage: thicknesses must lie in (0, 5] mm with minimum <= maximum; got "
                f"thick {self.thick}, thin {self.thin}, "
                f"minimum {self.minimum}, maximum {self.maximum}"
            )

    @classmethod
    def from_dict(cls, table: dict) -> CartilageSpec:
        """Return the spec from a plan's ``[cartilage]`` table (unknown keys refused; a
        plan reads its old keys as their new names first, `renamed`)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(table) - known)
        if unknown:
            raise InputError(f"cartilage: unknown key(s) {unknown}; known: {sorted(known)}")
        for key in ("kinds", "thick_kinds"):
            if table.get(key) is not None:
                table = {**table, key: tuple(table[key])}
        return cls(**table)

    def for_region(self, region: Region | None) -> CartilageSpec:
        """Return this spec with the joint kinds it leaves open (None) taken from `region`
        (none without a region: no joint gets cartilage)."""
        kinds = self.kinds
        thick = self.thick_kinds
        if kinds is None:
            kinds = () if region is None else region.cartilage_joints
        if thick is None:
            thick = () if region is None else region.thick_cartilage_joints
        return replace(self, kinds=kinds, thick_kinds=thick)

    def nominal(self, kind: str) -> float:
        """Return the study's thickness (mm) for a joint of `kind`."""
        return self.thick if kind in (self.thick_kinds or ()) else self.thin

    def thickness(self, kind: str, gap: np.ndarray) -> np.ndarray:
        """Return the layer thickness (mm) at points of a joint of `kind` with local `gap`
        (mm) across the joint (gap-limited: below `minimum` where the layer is to be cut
        away)."""
        gap = np.asarray(gap, dtype=np.float64)
        if self.mode == GAP_ADAPTIVE:
            return np.clip(0.5 * gap, self.minimum, self.maximum)
        if self.mode == GAP_LIMITED:
            return np.minimum(self.nominal(kind), 0.5 * (gap - LAYER_CLEARANCE_MM))
        return np.full(np.shape(gap), self.nominal(kind))


def renamed(table: Mapping[str, Any]) -> dict[str, Any]:
    """Return a ``[cartilage]`` table with the old keys of `RENAMED_KEYS` under their new
    names; raise `InputError` where a table gives a key under both."""
    both = [old for old, new in RENAMED_KEYS.items() if old in table and new in table]
    if both:
        old = both[0]
        raise InputError(
            f"cartilage: {old} is the old name of {RENAMED_KEYS[old]}, and both are given; "
            f"keep {RENAMED_KEYS[old]}",
            key=(old,),
        )
    return {RENAMED_KEYS.get(key, key): value for key, value in table.items()}


@dataclass(frozen=True)
class CartilageLayer:
    """The cartilage of one bone at one joint.

    mesh : the closed solid (mm), bottom on the bone, top facing `facing`.
    base : the open patch of the bone's surface the layer is bonded to (mm).
    thickness : (n,) float, mm - the layer's thickness at each vertex of `base`.
    normals : (n, 3) float - the unit directions `base` was extruded along (the bone's
        outward normals): the top is ``base.vertices + normals * thickness``. None for a
        layer built without them (`directions` then takes the base's own vertex normals).
    nominal : mm - the study's thickness for its joint (`CartilageSpec.nominal`).
    trimmed_area : mm^2 - the joint surface left bare because the joint space there is
        narrower than two of the thinnest layers (gap-limited).
    """

    joint: str
    kind: str
    bone: str
    facing: str
    mesh: trimesh.Trimesh
    base: trimesh.Trimesh
    thickness: np.ndarray
    normals: np.ndarray | None = None
    nominal: float | None = None
    trimmed_area: float = 0.0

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

    @property
    def thinned_fraction(self) -> float:
        """The share of the bonded area where the layer is thinner than its `nominal`
        thickness by more than `THINNED_MM` (fitted to a narrow joint space), 0 to 1."""
        if self.nominal is None:
            return 0.0
        thinned = self.thickness < self.nominal - THINNED_MM
        per_face = thinned[np.asarray(self.base.faces)].mean(axis=1)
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
        """Return the layer's figures for reports: joint, bones, volume, area, thickness,
        and where it was fitted to the joint space."""
        return {
            "joint": self.joint,
            "kind": self.kind,
            "bone": self.bone,
            "facing": self.facing,
            "volume_mm3": round(self.volume, 2),
            "area_mm2": round(self.area, 2),
            "mean_thickness_mm": round(self.mean_thickness, 3),
            "least_thickness_mm": round(float(self.thickness.min()), 3),
            "nominal_thickness_mm": self.nominal,
            "thinned_fraction": round(self.thinned_fraction, 3),
            "trimmed_area_mm2": round(self.trimmed_area, 2),
        }


def cartilage_layers(anatomy, spec: CartilageSpec) -> tuple[CartilageLayer, ...]:
    """Return the cartilage layers of every joint of `anatomy` whose kind `spec` covers
    (the kinds it leaves open, its region's), one per bone of each joint."""
    spec = spec.for_region(anatomy.region)
    layers = []
    normals: dict[str, np.ndarray] = {}
    for joint in anatomy.joints:
        if joint.kind not in spec.kinds:
            continue
        pair: list[CartilageLayer] = []
        for surface in joint.surfaces:
            mesh = anatomy.bone(surface.bone).mesh
            if surface.bone not in normals:
                # The bone's normals smoothed as the edge is: a faceted bone's own vertex
                # normals scatter by several degrees from one vertex to the next, which
                # would skew the prisms and tooth the top's rim.
                normals[surface.bone] = diffused(
                    mesh, np.asarray(mesh.vertex_normals), EDGE_SMOOTHING_MM
                )
            layer = _layer(mesh, normals[surface.bone], surface, joint, spec)
            if layer is not None:
                pair.append(layer)
        if spec.mode == GAP_LIMITED and len(pair) == 2:
            pair = _kept_apart(*pair)
        layers.extend(pair)
    return tuple(layers)


def _kept_apart(a: CartilageLayer, b: CartilageLayer) -> list[CartilageLayer]:
    """Return the two layers of a joint thinned where either's top comes within half of
    `LAYER_CLEARANCE_MM` of the other: half the gap on each side keeps them apart where
    the two surfaces are parallel, but not everywhere the joint space narrows obliquely
    (each side measures its gap to the other bone, not to the other layer). A round thins
    both; they are apart when a round changes neither."""
    for _ in range(MAX_PARTING_ROUNDS):
        thinner_a, thinner_b = _thinned_off(a, b), _thinned_off(b, a)
        if thinner_a is a and thinner_b is b:
            break
        a, b = thinner_a, thinner_b
    return [a, b]


def _thinned_off(layer: CartilageLayer, other: CartilageLayer) -> CartilageLayer:
    """Return `layer` thinner where its prisms reach within half of `LAYER_CLEARANCE_MM`
    of `other`: measured along the extrusion directions from its base (a ray from each
    vertex, and from points inside each face, `_FACE_SAMPLES`: a flat top between
    corners clear of a curved surface can still cut it), by the shortfall, no thinner
    than a micron."""
    faces = np.asarray(layer.base.faces)
    base, directions = np.asarray(layer.base.vertices), layer.directions
    corners = np.einsum("sk,mkj->smj", _FACE_SAMPLES, base[faces]).reshape(-1, 3)
    aims = np.einsum("sk,mkj->smj", _FACE_SAMPLES, directions[faces]).reshape(-1, 3)
    heights = np.einsum("sk,mk->sm", _FACE_SAMPLES, layer.thickness[faces]).ravel()
    starts = np.vstack([base, corners])
    aims = np.vstack([directions, aims / np.linalg.norm(aims, axis=1, keepdims=True)])
    room = _room(other.mesh, starts, aims)
    short = np.maximum(np.r_[layer.thickness, heights] - (room - 0.5 * LAYER_CLEARANCE_MM), 0.0)
    if not short.any():
        return layer
    shortfall = short[: len(base)].copy()
    per_face = short[len(base) :].reshape(len(_FACE_SAMPLES), len(faces)).max(axis=0)
    np.maximum.at(shortfall, faces.ravel(), np.repeat(per_face, 3))
    thickness = np.maximum(layer.thickness - shortfall, 1e-3)
    return replace(
        layer, mesh=extrude_shell(base, faces, directions, thickness), thickness=thickness
    )


def _room(solid: trimesh.Trimesh, starts: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Return how far (mm) each ray from `starts` (n, 3) along unit `directions` runs
    before it meets `solid`, inf where it misses (Embree's first hits)."""
    room = np.full(len(starts), np.inf)
    points, rays, _ = solid.ray.intersects_location(starts, directions, multiple_hits=False)
    if len(rays):
        room[rays] = np.einsum("ij,ij->i", points - starts[rays], directions[rays])
    return room


def _layer(bone_mesh, bone_normals, surface, joint, spec: CartilageSpec) -> CartilageLayer | None:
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
    # The joint's gaps at its faces, carried to the cut's vertices: the distance to the
    # other bone, measured once with the joint (curvature changes it by microns).
    gap = cut.carry(_vertex_gap(bone_mesh, faces, np.asarray(surface.gap), cut.parents))
    fitted = _fitted(cut.vertices, cut.faces, normals, gap, near, joint.kind, spec)
    if fitted is None:
        return None
    vertices, patch, normals, thickness, trimmed = fitted
    return CartilageLayer(
        joint=joint.name,
        kind=joint.kind,
        bone=surface.bone,
        facing=joint.other(surface.bone),
        mesh=extrude_shell(vertices, patch, normals, thickness),
        base=trimesh.Trimesh(vertices=vertices, faces=patch, process=False),
        thickness=thickness,
        normals=normals,
        nominal=spec.nominal(joint.kind),
        trimmed_area=trimmed,
    )


def _fitted(vertices, patch, normals, gap, surface, kind: str, spec: CartilageSpec):
    """Return (vertices, faces, unit normals, thickness, trimmed area mm^2) of a layer on
    the base patch (`vertices` (n, 3) mm on the bone `surface`, `patch` (m, 3), extrusion
    `normals` (n, 3)) of a joint of `kind`, its thickness from the local `gap` (n,) mm
    to the facing bone as `spec` says; None if nothing is left."""
    thickness = spec.thickness(kind, gap)
    trimmed = 0.0
    if spec.mode == GAP_LIMITED and thickness.min() < spec.minimum:
        # The bones all but touch there: no layer of `minimum` fits on both sides. Cut it
        # away along the line where it would be that thin (a smooth line through the
        # triangles, as the outline is), the rest keeping its fitted thickness.
        whole = trimesh.Trimesh(vertices, patch, process=False).area
        narrow = _cleaned(cut_below(vertices, patch, spec.minimum - thickness))
        if narrow is None:
            return None
        # The new line's points lie on the chords of the base's triangles: put them back
        # on the bone, where the base is bonded.
        vertices, patch = closest_points(surface, narrow.vertices).points, narrow.faces
        normals, thickness = narrow.carry(normals), narrow.carry(thickness)
        trimmed = whole - trimesh.Trimesh(vertices, patch, process=False).area
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    return vertices, patch, normals, thickness, float(trimmed)


def refitted(
    layers: Sequence[CartilageLayer],
    bones: Mapping[str, trimesh.Trimesh],
    spec: CartilageSpec,
    moved: str,
) -> tuple[tuple[CartilageLayer, ...], list[str]]:
    """Return `layers` with those of the joints of the bone `moved` (a realignment turned
    it) fitted again to their joint spaces as they now are (`bones`: the current
    surfaces), as `spec` says, and the joints fitted; fixed layers, and the other joints,
    as they were. A layer keeps its base (what it trimmed stays bare) and takes the
    thickness of its new gap."""
    if spec.mode == FIXED:
        return tuple(layers), []
    out: list[CartilageLayer | None] = []
    for layer in layers:
        if moved not in (layer.bone, layer.facing) or layer.facing not in bones:
            out.append(layer)
            continue
        vertices = np.asarray(layer.base.vertices)
        # Where the gap is wider than two layers of the most any mode gives, it limits none.
        widest = 2.0 * max(spec.nominal(layer.kind), spec.maximum) + LAYER_CLEARANCE_MM
        gap = np.nan_to_num(-signed_distance(bones[layer.facing], vertices, widest), nan=widest)
        fitted = _fitted(
            vertices,
            np.asarray(layer.base.faces),
            layer.directions,
            gap,
            bones[layer.bone],
            layer.kind,
            spec,
        )
        if fitted is None:
            out.append(None)
            continue
        vertices, patch, normals, thickness, trimmed = fitted
        out.append(
            replace(
                layer,
                mesh=extrude_shell(vertices, patch, normals, thickness),
                base=trimesh.Trimesh(vertices=vertices, faces=patch, process=False),
                thickness=thickness,
                normals=normals,
                trimmed_area=layer.trimmed_area + trimmed,
            )
        )
    if spec.mode == GAP_LIMITED:
        _part_joints(out, moved)
    joints = sorted(
        {
            layer.joint
            for layer in layers
            if moved in (layer.bone, layer.facing) and layer.facing in bones
        }
    )
    return tuple(layer for layer in out if layer is not None), joints


def _part_joints(layers: list[CartilageLayer | None], moved: str) -> None:
    """Part, in place, the two layers of each joint of the bone `moved` (`_kept_apart`)."""
    at = {
        (layer.joint, layer.bone): i
        for i, layer in enumerate(layers)
        if layer is not None and moved in (layer.bone, layer.facing)
    }
    for (joint, bone), i in at.items():
        j = at.get((joint, layers[i].facing))
        if j is not None and bone == moved:
            layers[i], layers[j] = _kept_apart(layers[i], layers[j])


def overlap_fractions(
    layers: Sequence[CartilageLayer], bones: Mapping[str, trimesh.Trimesh]
) -> list[float]:
    """Return, per layer of `layers`, the share of its bonded area whose top lies inside
    what faces it: the facing layer across its joint (if still there) or the facing bone
    (`bones`, the current surfaces, if still there). Measured on the layers as they are:
    two layers that overlap interpenetrate."""
    facing = {(layer.joint, layer.bone): layer for layer in layers}
    out = []
    for layer in layers:
        top = layer.top
        inside = np.zeros(len(top), dtype=bool)
        across = facing.get((layer.joint, layer.facing))
        for solid in (across.mesh if across else None, bones.get(layer.facing)):
            if solid is not None:
                inside |= _contains(solid, top)
        per_face = inside[np.asarray(layer.base.faces)].mean(axis=1)
        out.append(float(np.sum(per_face * layer.base.area_faces) / layer.area))
    return out


def _contains(solid: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Return which `points` (n, 3) mm lie inside the closed `solid` (ray parity; only the
    points within its bounding box are cast)."""
    inside = np.zeros(len(points), dtype=bool)
    boxed = np.flatnonzero(
        np.all((points >= solid.bounds[0]) & (points <= solid.bounds[1]), axis=1)
    )
    if len(boxed):
        inside[boxed] = solid.contains(points[boxed])
    return inside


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


def layers_summary(
    layers: Sequence[CartilageLayer], bones: Mapping[str, trimesh.Trimesh]
) -> list[dict]:
    """Return per joint: the volume of its cartilage, and each layer's volume, area,
    thickness, where it was fitted to the joint space, and its overlap with what faces it
    (`overlap_fractions` against the current `bones`), for construct.json."""
    by_joint: dict[str, list[tuple[CartilageLayer, float]]] = {}
    for layer, overlap in zip(layers, overlap_fractions(layers, bones), strict=True):
        by_joint.setdefault(layer.joint, []).append((layer, overlap))
    return [
        {
            "joint": joint,
            "kind": group[0][0].kind,
            "volume_mm3": round(sum(layer.volume for layer, _ in group), 2),
            "layers": [
                layer.summary() | {"overlap_fraction": round(overlap, 3)}
                for layer, overlap in group
            ],
        }
        for joint, group in by_joint.items()
    ]
