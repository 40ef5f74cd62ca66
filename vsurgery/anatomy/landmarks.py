"""Measure a bone's landmarks: centre of volume, principal axes of inertia, long axis.

The long axis of a metacarpal (its *primary axis*, along which the grip loads it) is the
principal axis of least inertia, through the centre of volume, pointing distally. The long
axis of the radius and the ulna is that of the shaft (`shaft_axis`): the wide distal end
of a bone cut 40 to 60 mm from the joint tilts the axis of inertia. The axis's ends are
where the line leaves the bone's extent. All points are
(3,) float, mm, in the anatomy's frame; axes are unit vectors.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import trimesh

from vsurgery.anatomy.frozen import read_only
from vsurgery.errors import AnatomyError


@dataclass(frozen=True, eq=False, kw_only=True)
class Landmarks:
    """The landmarks of one bone.

    centroid : (3,) float, mm - centre of volume.
    inertia_axes : (3, 3) float - principal axes of inertia as rows, least moment first.
    inertia_moments : (3,) float, mm^5 - principal moments of the unit-density solid.
    long_axis : (3,) float or None - unit vector of the long (primary) axis, pointing
        distally; None for a bone without one (a carpal).
    points : named points, (3,) float, mm (``proximal_end``, ``distal_end`` of a long bone;
        the importer may add others, such as ``radial_styloid``).
    """

    centroid: np.ndarray
    inertia_axes: np.ndarray
    inertia_moments: np.ndarray
    long_axis: np.ndarray | None = None
    points: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        object.__setattr__(self, "centroid", read_only(self.centroid))
        object.__setattr__(self, "inertia_axes", read_only(self.inertia_axes))
        object.__setattr__(self, "inertia_moments", read_only(self.inertia_moments))
        if self.long_axis is not None:
            object.__setattr__(self, "long_axis", read_only(self.long_axis))
        object.__setattr__(
            self, "points", MappingProxyType({k: read_only(v) for k, v in self.points.items()})
        )

    def transformed(self, transform: np.ndarray) -> Landmarks:
        """Return the landmarks moved by a rigid `transform` (4, 4): points move, axes turn."""
        rotation = np.asarray(transform)[:3, :3]
        return Landmarks(
            centroid=trimesh.transform_points(self.centroid[None], transform)[0],
            inertia_axes=self.inertia_axes @ rotation.T,
            inertia_moments=self.inertia_moments,
            long_axis=None if self.long_axis is None else rotation @ self.long_axis,
            points={
                k: trimesh.transform_points(v[None], transform)[0] for k, v in self.points.items()
            },
        )

    def with_points(self, **points: np.ndarray) -> Landmarks:
        """Return these landmarks with named `points` added or replaced."""
        return Landmarks(
            centroid=self.centroid,
            inertia_axes=self.inertia_axes,
            inertia_moments=self.inertia_moments,
            long_axis=self.long_axis,
            points={**self.points, **points},
        )


def principal_axes(mesh: trimesh.Trimesh, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (centroid, axes as rows least moment first, moments) of a closed surface.

    The moments are of the solid of unit density, mm^5; the sign of each axis is arbitrary.
    """
    if not mesh.is_volume:
        raise AnatomyError(f"{name}: the surface is not a closed volume; landmarks need one")
    properties = trimesh.triangles.mass_properties(mesh.triangles, density=1.0)
    moments, vectors = np.linalg.eigh(np.asarray(properties.inertia))
    return np.asarray(properties.center_mass), vectors.T, moments


def shaft_axis(
    points: np.ndarray, rough: np.ndarray, slabs: int = 6, weights: np.ndarray | None = None
) -> np.ndarray:
    """Return the axis of a long bone's shaft, unit, pointing as `rough` (3,) does.

    The shaft is the proximal 45 % of the bone along `rough`; the axis is the line fitted
    through the centroids of the surface `points` (n, 3) mm in `slabs` slabs across it,
    weighted by `weights` (n,) (face areas for face centres: the centroid of the surface,
    not of however its vertices happen to be spread).
    """
    weights = np.ones(len(points)) if weights is None else np.asarray(weights, dtype=np.float64)
    along = points @ rough
    lo, hi = along.min(), along.max()
    edges = np.linspace(lo, lo + 0.45 * (hi - lo), slabs + 1)
    slab = np.digitize(along, edges) - 1
    inside = (slab >= 0) & (slab < slabs)
    counts = np.bincount(slab[inside], minlength=slabs)
    if np.any(counts < 3):
        return rough
    total = np.bincount(slab[inside], weights=weights[inside], minlength=slabs)
    centres = (
        np.stack(
            [
                np.bincount(
                    slab[inside], weights=weights[inside] * points[inside, k], minlength=slabs
                )
                for k in range(3)
            ],
            axis=1,
        )
        / total[:, None]
    )
    _, _, vt = np.linalg.svd(centres - centres.mean(axis=0))
    axis = vt[0]
    return axis if axis @ rough >= 0 else -axis


def measure(
    mesh: trimesh.Trimesh, name: str, distal: np.ndarray | None, shaft: bool = False
) -> Landmarks:
    """Return the landmarks of bone `name` (closed surface, mm).

    `distal` (3,) orients the long axis of a long bone (radius, ulna, metacarpal); pass
    None for a carpal, which has no long axis. `shaft`: the long axis is the shaft's
    (`shaft_axis`: a forearm bone's wide distal end tilts its principal axis).
    """
    centroid, axes, moments = principal_axes(mesh, name)
    if distal is None:
        return Landmarks(centroid=centroid, inertia_axes=axes, inertia_moments=moments)
    axis = axes[0] if axes[0] @ distal >= 0 else -axes[0]
    if shaft:
        axis = shaft_axis(
            np.asarray(mesh.triangles_center), axis, weights=np.asarray(mesh.area_faces)
        )
    along = (np.asarray(mesh.vertices) - centroid) @ axis
    return Landmarks(
        centroid=centroid,
        inertia_axes=axes,
        inertia_moments=moments,
        long_axis=axis,
        points={
            "proximal_end": centroid + along.min() * axis,
            "distal_end": centroid + along.max() * axis,
        },
    )
