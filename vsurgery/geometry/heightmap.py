"""Height maps: the outer surface of a set of bones seen along one direction.

A `HeightMap` casts one ray per grid point of a plane (origin, frame) down its normal and
keeps the first bone surface each ray meets: its height above the plane's origin along
the normal and which bone it belongs to. Implants use it to find where bones meet on a
surface (the four-corner point), to fit the plane a plate rests on, and to check how far a
plate stands above the bone. Clefts between bones (joint lines, the pit where four bones
meet) read as deep pits; `closed` fills those narrower than a given width, as the tendons
gliding over them do.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class HeightMap:
    """The first bone surface under each grid point.

    origin : (3,) mm and frame (3, 3) (columns e1, e2, e3): the plane and its normal e3.
    uv : (n, 2) float, mm - the grid points' coordinates along e1 and e2.
    height : (n,) float, mm - the surface's height above the plane along e3 (-inf: no bone).
    owner : (n,) int - index into `bones` of the bone hit (-1: none).
    """

    origin: np.ndarray
    frame: np.ndarray
    uv: np.ndarray
    height: np.ndarray
    owner: np.ndarray
    bones: tuple[str, ...]

    @property
    def hit(self) -> np.ndarray:
        """Which grid points met a bone, (n,) bool."""
        return self.owner >= 0

    def points(self) -> np.ndarray:
        """The surface points met, (n, 3) mm (NaN where none)."""
        frame = self.frame
        height = np.where(self.hit, self.height, np.nan)
        return self.origin + self.uv @ frame[:, :2].T + height[:, None] * frame[:, 2]

    def closed(self, radius: float, at: np.ndarray | None = None) -> np.ndarray:
        """Return the surface with its clefts and pits closed: the morphological closing of
        the height field by a disc of `radius` mm (the highest surface within `radius` of
        each point, then the lowest of those within `radius`), at the grid point nearest
        each point of `at` (m, 2) (default: the grid), (m,) mm; -inf beyond the bones.

        A joint line or the pit where four bones meet, narrower than 2 `radius`, fills in
        as the tendons gliding over it see it; slopes and bumps wider than that keep
        their height. The map must lie on a `square_grid`.
        """
        side = round(np.sqrt(len(self.uv)))
        spacing = float(self.uv[1, 1] - self.uv[0, 1]) if side > 1 else 1.0
        if side * side != len(self.uv) or spacing <= 0:
            raise ValueError("closed() needs a height map on a square_grid")
        steps = int(np.floor(radius / spacing))
        offsets = np.arange(-steps, steps + 1)
        disc = (offsets[:, None] ** 2 + offsets[None, :] ** 2) * spacing**2 <= radius**2
        field = self.height.reshape(side, side)
        closed = ndimage.grey_erosion(
            ndimage.grey_dilation(field, footprint=disc, mode="nearest"),
            footprint=disc,
            mode="nearest",
        ).ravel()
        if at is None:
            return closed
        return closed[cKDTree(self.uv).query(np.asarray(at, dtype=np.float64))[1]]


def square_grid(half_extent: float, spacing: float) -> np.ndarray:
    """Return the points (n, 2) mm of a square grid of `spacing` covering
    [-half_extent, half_extent]^2, on whole multiples of `spacing` (so that grids of two
    extents share their points)."""
    steps = int(np.ceil(half_extent / spacing - 1e-9))
    ticks = spacing * np.arange(-steps, steps + 1)
    u, v = np.meshgrid(ticks, ticks, indexing="ij")
    return np.column_stack([u.ravel(), v.ravel()])


def height_map(
    meshes: Mapping[str, trimesh.Trimesh],
    origin: np.ndarray,
    frame: np.ndarray,
    uv: np.ndarray,
    reach: float = 60.0,
) -> HeightMap:
    """Return the height map of `meshes` (closed surfaces, mm) under the grid `uv` (n, 2)
    of the plane through `origin` with `frame`; rays start `reach` mm above the plane.

    A ray that starts inside a bone (its first hit leaves the bone) reads that bone at the
    start's height: with `reach` 0, the map says which bone lies under each point of a
    plate's seat once the bone above it is reamed away.
    """
    origin = np.asarray(origin, dtype=np.float64)
    frame = np.asarray(frame, dtype=np.float64)
    uv = np.asarray(uv, dtype=np.float64)
    normal = frame[:, 2]
    starts = origin + uv @ frame[:, :2].T + reach * normal
    directions = np.repeat(-normal[None], len(uv), axis=0)
    height = np.full(len(uv), -np.inf)
    owner = np.full(len(uv), -1)
    names = tuple(meshes)
    for index, name in enumerate(names):
        mesh = meshes[name]
        hits, rays, faces = mesh.ray.intersects_location(starts, directions, multiple_hits=False)
        if not len(rays):
            continue
        h = (hits - origin) @ normal
        leaving = np.asarray(mesh.face_normals)[faces] @ -normal > 0
        h[leaving] = reach
        higher = h > height[rays]
        height[rays[higher]] = h[higher]
        owner[rays[higher]] = index
    return HeightMap(origin, frame, uv, height, owner, names)
