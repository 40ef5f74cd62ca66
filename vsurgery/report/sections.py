"""Beam readings of solids: a screw's axial and bending stress at a cross-section.

A screw meshed as a solid carries, at a cross-section along its axis, an axial force and a
bending moment. Both are read from the stress of the elements whose centres lie in a thin
slab about the section: the axial component sigma_ss = t . sigma . t (t the unit axis) of
each element's mean stress is fitted, by volume-weighted least squares, with the field of
beam theory, a + b . y, y the centre's offset from the axis across it. For such a linear
field an element's mean is its value at its centre, so a bar in tension or bending is read
exactly. Then, for a circular section of radius r:

- the axial stress a, MPa (positive in tension), and the axial force N = a pi r^2, N;
- the bending stress |b| r at the outer fibre, MPa, and the moment M = |b| pi r^4 / 4, N mm,
  about the direction normal to both the axis and b.

Units: mm, N, MPa.
"""

from __future__ import annotations

import numpy as np

from vsurgery.fe.elements import ElementType
from vsurgery.fe.meshes import element_volumes
from vsurgery.solvers.solution import tensor

#: The fewest elements in a slab for a reading (the fit has three unknowns).
MIN_ELEMENTS = 6


def element_centres(nodes: np.ndarray, connectivity: np.ndarray, kind: ElementType) -> np.ndarray:
    """Return each element's corner centroid (m, 3), mm."""
    return nodes[connectivity[:, : kind.corners]].mean(axis=1)


def section_stress(
    nodes: np.ndarray,
    connectivity: np.ndarray,
    kind: ElementType,
    stress: np.ndarray,
    origin: np.ndarray,
    axis: np.ndarray,
    at: float,
    radius: float,
    slab: float,
) -> dict[str, float] | None:
    """Return the beam reading of the section `at` mm along `axis` from `origin` of a solid
    (`nodes` (n, 3) mm, its elements `connectivity` of type `kind`, their integration-point
    stress (m, q, 6) MPa): ``axial_MPa``, ``bending_MPa`` (at the outer fibre `radius` mm),
    ``axial_force_N``, ``bending_moment_Nmm`` and ``elements`` (how many the slab held).
    The slab takes the elements whose centres lie within `slab` mm of the section and within
    `radius` of the axis. None where it holds too few to read (`MIN_ELEMENTS`) or they do
    not spread across the section."""
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    centres = element_centres(nodes, connectivity, kind) - np.asarray(origin, dtype=np.float64)
    along = centres @ axis
    across = centres - np.outer(along, axis)
    inside = (np.abs(along - at) <= slab) & (np.linalg.norm(across, axis=1) <= radius)
    if inside.sum() < MIN_ELEMENTS:
        return None
    sigma = tensor(np.asarray(stress, dtype=np.float64)[inside].mean(axis=1))
    axial = np.einsum("i,mij,j->m", axis, sigma, axis)
    # two directions across the axis
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    y = np.column_stack([across[inside] @ e1, across[inside] @ e2])
    weight = np.sqrt(np.abs(element_volumes(nodes, connectivity[inside], kind)))
    design = np.column_stack([np.ones(len(y)), y]) * weight[:, None]
    if np.linalg.matrix_rank(design, tol=1e-9 * np.abs(design).max()) < 3:
        return None
    (a, b1, b2), *_ = np.linalg.lstsq(design, axial * weight, rcond=None)
    gradient = float(np.hypot(b1, b2))  # MPa/mm
    return {
        "at_mm": float(at),
        "axial_MPa": float(a),
        "bending_MPa": gradient * radius,
        "axial_force_N": float(a) * np.pi * radius**2,
        "bending_moment_Nmm": gradient * np.pi * radius**4 / 4.0,
        "elements": int(inside.sum()),
    }
