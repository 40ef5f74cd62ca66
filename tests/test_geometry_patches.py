"""Cutting surfaces along level lines, smoothing fields over them, relaxing a patch's edge."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.geometry.collision import closest_points
from vsurgery.geometry.patches import (
    SNAP,
    boundary_neighbours,
    cut_below,
    diffused,
    relaxed_boundary,
    smoothed_indicator,
)


def grid(n: int = 10, size: float = 10.0) -> trimesh.Trimesh:
    """A flat square of `size` mm split into n x n cells of two triangles, normal +z."""
    x, y = np.meshgrid(np.linspace(0, size, n + 1), np.linspace(0, size, n + 1))
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i = np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]
    a, b, c, d = i.ravel(), i.ravel() + 1, i.ravel() + n + 2, i.ravel() + n + 1
    faces = np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return trimesh.Trimesh(vertices, faces, process=False)


def test_a_linear_field_is_cut_exactly_along_its_level_line():
    square = grid()
    # x - 3.5 crosses the grid's edges half way: the part kept is 3.5 x 10 mm exactly.
    cut = cut_below(square.vertices, square.faces, square.vertices[:, 0] - 3.5)
    kept = trimesh.Trimesh(cut.vertices, cut.faces, process=False)
    assert kept.area == pytest.approx(35.0, rel=1e-12)
    assert kept.vertices[:, 0].max() == pytest.approx(3.5, abs=1e-12)
    # The winding is the surface's: every kept triangle faces +z.
    assert np.all(kept.face_normals[:, 2] > 0.999)
    # A line within `SNAP` of an edge's length from a grid line is moved onto it (no
    # sliver): x - 3.1 crosses at 0.1 of the 1 mm edges.
    assert SNAP > 0.1
    cut = cut_below(square.vertices, square.faces, square.vertices[:, 0] - 3.1)
    assert trimesh.Trimesh(cut.vertices, cut.faces).area == pytest.approx(30.0, rel=1e-12)
    # Beyond the line, the vertex moves onto it instead: nothing beyond it is kept.
    cut = cut_below(square.vertices, square.faces, square.vertices[:, 0] - 3.9)
    assert trimesh.Trimesh(cut.vertices, cut.faces).area == pytest.approx(39.0, rel=1e-12)
    assert cut.vertices[:, 0].max() == pytest.approx(3.9, abs=1e-12)
    np.testing.assert_allclose(cut.carry(square.vertices), cut.vertices, atol=1e-12)


def test_a_cut_carries_values_along_the_edges_it_splits():
    square = grid()
    field = square.vertices[:, 0] + 0.5 * square.vertices[:, 1] - 6.0
    cut = cut_below(square.vertices, square.faces, field)
    # A linear value carried to the new vertices is the value at their position.
    carried = cut.carry(3.0 * square.vertices[:, 0] - square.vertices[:, 1])
    np.testing.assert_allclose(carried, 3.0 * cut.vertices[:, 0] - cut.vertices[:, 1])
    assert np.all(cut.vertices[:, 0] + 0.5 * cut.vertices[:, 1] - 6.0 <= 1e-12)


def test_diffusion_keeps_a_constant_and_spreads_a_step_over_about_its_length():
    square = grid(40, 20.0)  # 0.5 mm cells
    np.testing.assert_allclose(diffused(square, np.full(len(square.vertices), 2.0), 1.0), 2.0)
    # The indicator of the half x < 10 mm, smoothed over 1 mm: 0.5 near its edge (by
    # symmetry), nearly 1 and 0 a few millimetres to either side.
    faces = np.flatnonzero(square.triangles_center[:, 0] < 10.0)
    smooth = smoothed_indicator(square, faces, 1.0)
    x, y = square.vertices[:, 0], square.vertices[:, 1]
    middle = (y > 5) & (y < 15)
    assert smooth[middle & np.isclose(x, 10.0)] == pytest.approx(0.5, abs=0.05)
    assert np.all(smooth[middle & (x < 6.0)] > 0.95)
    assert np.all(smooth[middle & (x > 14.0)] < 0.05)


def test_a_relaxed_edge_is_straighter_and_stays_on_the_surface():
    # A patch of a ball cut by a zigzag: its edge straightens, its vertices stay on it.
    ball = trimesh.creation.icosphere(subdivisions=4, radius=10.0)
    v = ball.vertices
    field = v[:, 2] - 3.0 + 0.4 * np.sign(np.sin(8.0 * np.arctan2(v[:, 1], v[:, 0])))
    cut = cut_below(v, ball.faces, -field)  # the cap above the zigzag

    def zigzag(points: np.ndarray) -> float:
        on, before, after = boundary_neighbours(cut.faces)
        return float(
            np.linalg.norm(points[on] - 0.5 * (points[before] + points[after]), axis=1).mean()
        )

    relaxed = relaxed_boundary(cut.vertices, cut.faces, ball)
    assert zigzag(relaxed) < 0.6 * zigzag(cut.vertices)
    assert closest_points(ball, relaxed).distance.max() < 1e-9
    # Only the edge moved, and no triangle turned over.
    on, _, _ = boundary_neighbours(cut.faces)
    inside = np.setdiff1d(np.arange(len(relaxed)), on)
    np.testing.assert_array_equal(relaxed[inside], cut.vertices[inside])
    after = trimesh.Trimesh(relaxed, cut.faces, process=False)
    before = trimesh.Trimesh(cut.vertices, cut.faces, process=False)
    assert np.all(np.einsum("ij,ij->i", after.face_normals, before.face_normals) > 0)
