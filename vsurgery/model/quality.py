"""Element quality: inverted and degenerate elements, angles and Jacobians per part.

An element is *valid* when the determinant of its Jacobian is positive at every
integration point and every node (as CalculiX checks it: ``nonpositive jacobian``); its
*scaled Jacobian* is the smallest of those determinants over the largest, 1 for an
undistorted straight-sided element and near 0 for a degenerate one. Tetrahedra also get
their smallest dihedral angle (a sliver has one near 0 deg). `check_quality` raises
`ModelError` naming the block and element of the first invalid element.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from vsurgery.errors import ModelError
from vsurgery.fe.model import ElementBlock
from vsurgery.solvers.embedded.shape import SHAPES

#: Elements whose scaled Jacobian falls below this are degenerate (a 1e-3 sliver).
DEGENERATE = 1e-3
_CHUNK = 20000


def jacobians(nodes: np.ndarray, block: ElementBlock) -> np.ndarray:
    """Return det J of every element of `block` at its Gauss points and nodes, (m, p)."""
    return element_jacobians(nodes, block.connectivity, block.element)


def element_jacobians(nodes: np.ndarray, connectivity: np.ndarray, element: str) -> np.ndarray:
    """Return det J of elements of type `element` (``"C3D15"``) with `connectivity` (m, k)
    into `nodes` (n, 3) mm, at their Gauss points and nodes, (m, p)."""
    shape = SHAPES[element]
    where = np.vstack([shape.points, shape.natural_nodes])
    gradients = shape.gradients(where)  # (p, n, 3)
    out = []
    for start in range(0, len(connectivity), _CHUNK):
        x = nodes[connectivity[start : start + _CHUNK]]  # (m, n, 3)
        jacobian = np.einsum("mni,pnj->mpij", x, gradients)
        out.append(np.linalg.det(jacobian))
    return np.concatenate(out) if out else np.zeros((0, len(where)))


def min_dihedral_deg(nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Return the smallest dihedral angle (deg) of each tetrahedron (corner nodes (m, 4))."""
    p = nodes[tets[:, :4]]
    angles = []
    for (a, b), (c, d) in (
        ((0, 1), (2, 3)),
        ((0, 2), (1, 3)),
        ((0, 3), (1, 2)),
        ((1, 2), (0, 3)),
        ((1, 3), (0, 2)),
        ((2, 3), (0, 1)),
    ):
        edge = p[:, b] - p[:, a]
        edge /= np.linalg.norm(edge, axis=1, keepdims=True)
        u = p[:, c] - p[:, a]
        w = p[:, d] - p[:, a]
        u -= np.einsum("ij,ij->i", u, edge)[:, None] * edge
        w -= np.einsum("ij,ij->i", w, edge)[:, None] * edge
        cosine = np.einsum("ij,ij->i", u, w) / (
            np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1)
        )
        angles.append(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
    return np.min(angles, axis=0)


def block_quality(nodes: np.ndarray, block: ElementBlock) -> dict[str, Any]:
    """Return a block's figures: elements, smallest and 1st-percentile scaled Jacobian,
    invalid elements, and for tetrahedra the smallest dihedral angle."""
    det = jacobians(nodes, block)
    scaled = det.min(axis=1) / np.maximum(np.abs(det).max(axis=1), 1e-300)
    figures: dict[str, Any] = {
        "elements": len(block),
        "min_scaled_jacobian": round(float(scaled.min()), 4),
        "p1_scaled_jacobian": round(float(np.percentile(scaled, 1)), 4),
        "invalid": int((scaled <= DEGENERATE).sum()),
        "first_invalid_element": (
            int(block.ids[np.argmax(scaled <= DEGENERATE)])
            if (scaled <= DEGENERATE).any()
            else None
        ),
    }
    if block.type.shape == "tetra":
        dihedral = min_dihedral_deg(nodes, block.connectivity)
        figures["min_dihedral_deg"] = round(float(dihedral.min()), 2)
        figures["p1_dihedral_deg"] = round(float(np.percentile(dihedral, 1)), 2)
    return figures


def check_quality(nodes: np.ndarray, blocks: Iterable[ElementBlock]) -> dict[str, dict[str, Any]]:
    """Return `block_quality` of every block; raise `ModelError` at the first block with an
    inverted or degenerate element, naming it."""
    report = {}
    for block in blocks:
        figures = block_quality(nodes, block)
        if figures["invalid"]:
            raise ModelError(
                f"{block.name}: {figures['invalid']} inverted or degenerate element(s) (scaled "
                f"Jacobian down to {figures['min_scaled_jacobian']:g}), the first element "
                f"{figures['first_invalid_element']}"
            )
        report[block.name] = figures
    return report
