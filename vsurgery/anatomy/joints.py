"""Find the joints of an anatomy: pairs of bones whose surfaces face each other across a gap.

On each bone of a pair, the *joint surface* is the patch of faces whose centre lies within
`max_gap` mm of the other bone, whose outward normal faces the other bone's surface there
(normals opposed within `max_angle`), and whose nearest point on the other bone lies in
front of it (within `max_angle` of its normal). These are the faces that carry cartilage
and contact. The *gap map* is the gap from each patch face's centre to the other
bone, mm: positive across a joint space, negative where the bones overlap (a signed
distance to the other bone, negated).

Each query is a vectorised nearest-point search of one bone's face centres against the
other bone (`vsurgery.geometry.collision.closest_points`), after an axis-aligned box test
that discards pairs farther apart than the gap. `find_joints` keeps its answer in the
cache (`vsurgery.cache`), keyed by the surfaces, the settings and this code, so an anatomy
loaded again does not search again.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np
import trimesh

from vsurgery import cache
from vsurgery.anatomy.frozen import read_only
from vsurgery.geometry import collision
from vsurgery.geometry.collision import closest_points
from vsurgery.plugins.types import Region

#: Default largest gap across a joint, mm: the joint space (two cartilage layers of 0.7 to
#: 0.8 mm, Faudot et al.) plus its widening towards the rim of the articular surface.
MAX_GAP_MM = 3.0
#: Default largest angle between a face's normal and the direction to the other bone, deg.
MAX_ANGLE_DEG = 60.0
#: Default least area of a joint surface on each bone, mm^2: below it, bones only graze.
MIN_AREA_MM2 = 3.0


@dataclass(frozen=True, eq=False, kw_only=True)
class JointSurface:
    """The joint-surface patch on one bone of a joint.

    faces : (k,) int - indices of the bone's faces in the patch, ascending.
    gap : (k,) float, mm - gap from each face's centre to the other bone, negative where
        it lies inside it.
    area : mm^2 - the patch's area.
    """

    bone: str
    faces: np.ndarray
    gap: np.ndarray
    area: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "faces", read_only(self.faces, np.int64))
        object.__setattr__(self, "gap", read_only(self.gap))


@dataclass(frozen=True, eq=False, kw_only=True)
class Joint:
    """Two bones facing each other: their names in their region's order, the kind of joint
    (the region's `Region.joint_kind`), and the joint surface on each."""

    bones: tuple[str, str]
    kind: str
    surfaces: tuple[JointSurface, JointSurface]

    @property
    def name(self) -> str:
        """``bone_a-bone_b``, the first bone first in the region's order (the wrist's:
        proximal, or radial, first)."""
        return f"{self.bones[0]}-{self.bones[1]}"

    @property
    def min_gap(self) -> float:
        """The narrowest gap across the joint, mm (negative if the bones overlap)."""
        return float(min(s.gap.min() for s in self.surfaces))

    @property
    def mean_gap(self) -> float:
        """The mean gap over both joint surfaces, mm."""
        return float(np.mean(np.concatenate([s.gap for s in self.surfaces])))

    def surface(self, bone: str) -> JointSurface:
        """Return the joint surface on `bone`."""
        for surface in self.surfaces:
            if surface.bone == bone:
                return surface
        raise KeyError(f"joint {self.name} does not involve {bone!r}")

    def other(self, bone: str) -> str:
        """Return the bone across the joint from `bone`."""
        return self.bones[1] if bone == self.bones[0] else self.bones[0]


def _ordered(a: str, b: str, region: Region | None) -> tuple[str, str]:
    """Return bones `a` and `b` in `region`'s order (as given where it does not tell)."""
    if region is None or region.order(a) <= region.order(b):
        return a, b
    return b, a


def _kind(a: str, b: str, region: Region | None) -> str:
    return "other" if region is None else region.joint_kind(a, b)


def facing_faces(
    mesh: trimesh.Trimesh,
    other: trimesh.Trimesh,
    max_gap: float = MAX_GAP_MM,
    max_angle: float = MAX_ANGLE_DEG,
) -> tuple[np.ndarray, np.ndarray]:
    """Return (faces, signed gap mm) of the faces of `mesh` that face `other` within
    `max_gap` mm and `max_angle` degrees (see the module's docstring)."""
    centres = np.asarray(mesh.triangles_center)
    lo, hi = other.bounds[0] - max_gap, other.bounds[1] + max_gap
    boxed = np.flatnonzero(np.all((centres >= lo) & (centres <= hi), axis=1))
    near = closest_points(other, centres[boxed], max_gap)
    hit = near.triangle >= 0
    found = boxed[hit]
    if not len(found):
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    normal = np.asarray(mesh.face_normals)[found]
    other_normal = np.asarray(other.face_normals)[near.triangle[hit]]
    towards = near.points[hit] - centres[found]
    distance = near.distance[hit]
    along = np.einsum("ij,ij->i", towards, normal)
    cos_limit = np.cos(np.radians(max_angle))
    opposed = np.einsum("ij,ij->i", normal, other_normal) <= -cos_limit
    # Within a hundredth of a millimetre the direction is noise; the normals decide alone.
    in_front = (np.abs(along) >= cos_limit * distance) | (distance < 1e-2)
    keep = opposed & in_front
    gap = np.where(along >= 0, distance, -distance)
    return found[keep], gap[keep]


def find_joint(
    a: str,
    mesh_a: trimesh.Trimesh,
    b: str,
    mesh_b: trimesh.Trimesh,
    max_gap: float = MAX_GAP_MM,
    max_angle: float = MAX_ANGLE_DEG,
    min_area: float = MIN_AREA_MM2,
    region: Region | None = None,
) -> Joint | None:
    """Return the joint between bones `a` and `b` (closed surfaces, mm) of `region`, or
    None when their surfaces do not face each other over at least `min_area` mm^2 on both."""
    lo = np.maximum(mesh_a.bounds[0], mesh_b.bounds[0])
    hi = np.minimum(mesh_a.bounds[1], mesh_b.bounds[1])
    if np.any(lo - hi > max_gap):
        return None
    surfaces = {}
    for name, mesh, other in ((a, mesh_a, mesh_b), (b, mesh_b, mesh_a)):
        faces, gap = facing_faces(mesh, other, max_gap, max_angle)
        area = float(np.asarray(mesh.area_faces)[faces].sum())
        if area < min_area:
            return None
        surfaces[name] = JointSurface(bone=name, faces=faces, gap=gap, area=area)
    first, second = _ordered(a, b, region)
    return Joint(
        bones=(first, second),
        kind=_kind(first, second, region),
        surfaces=(surfaces[first], surfaces[second]),
    )


def find_joints(
    meshes: dict[str, trimesh.Trimesh],
    pairs: Sequence[tuple[str, str]] | None = None,
    max_gap: float = MAX_GAP_MM,
    max_angle: float = MAX_ANGLE_DEG,
    min_area: float = MIN_AREA_MM2,
    region: Region | None = None,
) -> tuple[Joint, ...]:
    """Return the joints among `meshes` (bone name to closed surface, mm) of `region`, in
    its order. `pairs` limits the search to those pairs of bones (default: every pair)."""
    if pairs is None:
        pairs = list(combinations(meshes, 2))
    pairs = sorted(tuple(sorted(p)) for p in pairs)
    names = sorted({n for p in pairs for n in p})
    key = cache.content_key(
        [
            repr((pairs, max_gap, max_angle, min_area, [_ordered(*p, region) for p in pairs])),
            *(Path(m.__file__).read_bytes() for m in (collision, _this_module())),
            *(
                a
                for n in names
                for a in (np.asarray(meshes[n].vertices), np.asarray(meshes[n].faces))
            ),
        ]
    )

    def compute() -> dict[str, np.ndarray]:
        found = [
            find_joint(a, meshes[a], b, meshes[b], max_gap, max_angle, min_area, region)
            for a, b in pairs
        ]
        return joints_to_arrays(j for j in found if j is not None)

    return joints_from_arrays(cache.cached_arrays("joints", key, compute), meshes, region)


def joints_to_arrays(joints: Iterable[Joint]) -> dict[str, np.ndarray]:
    """Return `joints` as named arrays (``bone_a-bone_b/bone/faces`` and ``.../gap``), to
    store them (the cache, an importer's prebuilt data); `joints_from_arrays` reads them."""
    arrays: dict[str, np.ndarray] = {}
    for joint in joints:
        for surface in joint.surfaces:
            arrays[f"{joint.name}/{surface.bone}/faces"] = surface.faces
            arrays[f"{joint.name}/{surface.bone}/gap"] = surface.gap
    return arrays


def joints_from_arrays(
    arrays: Mapping[str, np.ndarray],
    meshes: Mapping[str, trimesh.Trimesh],
    region: Region | None = None,
) -> tuple[Joint, ...]:
    """Return the joints stored by `joints_to_arrays` among `meshes` (bone name to the
    surface the face indices refer to, mm), of `region` (their kinds, their order); other
    keys are ignored."""
    bones_of: dict[str, set[str]] = {}
    for key in arrays:
        if key.endswith("/faces") and key.count("/") == 2:
            name, bone, _ = key.split("/")
            bones_of.setdefault(name, set()).add(bone)
    joints = []
    for name in sorted(bones_of):
        # The name is "a-b" and a bone's name may hold a hyphen: the bones say which is a.
        a, b = sorted(bones_of[name], key=lambda bone: not name.startswith(f"{bone}-"))
        surfaces = tuple(
            JointSurface(
                bone=bone,
                faces=arrays[f"{name}/{bone}/faces"],
                gap=arrays[f"{name}/{bone}/gap"],
                area=float(
                    np.asarray(meshes[bone].area_faces)[arrays[f"{name}/{bone}/faces"]].sum()
                ),
            )
            for bone in (a, b)
        )
        joints.append(Joint(bones=(a, b), kind=_kind(a, b, region), surfaces=surfaces))
    return sort_joints(joints, region)


def _this_module():
    import sys

    return sys.modules[__name__]


def sort_joints(joints: Sequence[Joint], region: Region | None = None) -> tuple[Joint, ...]:
    """Return `joints` ordered by their bones' order in `region`, then by name."""

    def order(bone: str) -> int:
        return 0 if region is None else region.order(bone)

    return tuple(sorted(joints, key=lambda j: (order(j.bones[0]), order(j.bones[1]), j.name)))
