"""The cancellous core of a bone: the surface a set depth (the cortical thickness) inside it.

The depth is measured from the bone's pre-operative surface where it now lies
(`Construct.original`): a drill hole or a reaming cuts through the cortex and the core as
they were, it does not grow a new cortex around itself. The core is therefore computed on
the original surface and then intersected with the bone after surgery.

Method (measured on the shipped wrist's bones, NOTES.md): the bone is voxelised at `pitch`
(inside or outside), the Euclidean distance transform gives every inside sample its
distance to the surface to within a voxel, the samples near the wanted depth get their
exact distance to the surface's triangles, and marching cubes extracts the level set at
`depth`: a closed surface whose vertices lie within a few hundredths of a mm of the depth.
The exact distances are to the surface refined to edges of half the pitch, through a k-d
tree (at 2.6 mm deep, a sample's nearest refined vertex is within 0.002 mm of its nearest
surface point; the triangles' own closest points cost ten times as long on a radius).
Components smaller than `MIN_CORE_MM3` (specks in a thin part) are dropped; where the bone
is nowhere thicker than twice the depth, there is no core and the bone is all cortical.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

from vsurgery.geometry.fields import surface_from_field

#: Core components smaller than this are dropped, mm^3.
MIN_CORE_MM3 = 1.0


def cancellous_core(
    surface: trimesh.Trimesh, depth: float, pitch: float = 0.3
) -> trimesh.Trimesh | None:
    """Return the closed surface `depth` mm inside the closed `surface` (mm), or None
    where no part of the bone is that deep.

    pitch : mm, the sampling grid: the core's surface is as smooth as the grid is fine.
    """
    low = np.asarray(surface.bounds[0]) - 2.0 * pitch
    shape = np.ceil((np.asarray(surface.bounds[1]) + 2.0 * pitch - low) / pitch).astype(int) + 1
    axes = [low[i] + pitch * np.arange(shape[i]) for i in range(3)]
    samples = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    inside = trimesh.voxel.creation.voxelize(surface, pitch).fill().is_filled(samples)
    distance = ndimage.distance_transform_edt(inside.reshape(shape), sampling=pitch).ravel()
    if distance.max() < depth - pitch:
        return None
    # Marching cubes interpolates between neighbours of the level: those need exact values
    # (a sample's transform distance is off by up to a voxel).
    near = np.flatnonzero(np.abs(distance - depth) < 2.0 * pitch)
    vertices, _ = trimesh.remesh.subdivide_to_size(
        surface.vertices, surface.faces, max_edge=0.5 * pitch
    )
    distance[near] = cKDTree(vertices).query(samples[near])[0]
    if distance.max() <= depth:
        return None
    core = surface_from_field(distance.reshape(shape), low, pitch, level=depth, smoothing=0)
    pieces = [p for p in core.split(only_watertight=False) if abs(p.volume) >= MIN_CORE_MM3]
    if not pieces:
        return None
    return trimesh.util.concatenate(pieces) if len(pieces) > 1 else pieces[0]
