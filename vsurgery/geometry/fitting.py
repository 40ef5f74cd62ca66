"""Least-squares fits of simple shapes to points: the sphere of a joint surface's curvature.

Points are (n, 3) float, mm.
"""

from __future__ import annotations

import numpy as np


def sphere_centre(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Return the centre (3,) mm and radius (mm) of the least-squares sphere through
    `points` (n, 3) mm (the algebraic fit: |p|^2 = 2 c.p + r^2 - |c|^2)."""
    a = np.column_stack([2.0 * points, np.ones(len(points))])
    solution, *_ = np.linalg.lstsq(a, np.einsum("ij,ij->i", points, points), rcond=None)
    centre = solution[:3]
    return centre, float(np.sqrt(solution[3] + centre @ centre))
