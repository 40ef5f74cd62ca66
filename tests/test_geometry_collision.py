"""Collision and distance queries: analytic values for spheres, rigid-motion invariance,
segment distances against a dense sampling."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from strategies import rigid_transforms

from vsurgery.geometry.collision import (
    Collider,
    depth_inside,
    intersects,
    overlap_depth,
    penetration_depth,
    proximity,
    segment_distances,
)

RADIUS = 5.0


def sphere(x: float = 0.0) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=RADIUS).apply_translation([x, 0, 0])


def test_separated_spheres_distance():
    a, b = Collider(sphere()), Collider(sphere(10.5))
    near = proximity(a, b)
    assert near.distance == pytest.approx(0.5, abs=1e-9)  # icosphere poles lie on the axis
    np.testing.assert_allclose(near.point_a, [5.0, 0, 0], atol=1e-9)
    assert not intersects(a, b)
    assert penetration_depth(a, b) == 0.0


def test_overlapping_spheres_penetration_is_the_overlap():
    # Two radius-5 spheres 9 mm apart overlap by 1 mm along the axis.
    a, b = Collider(sphere()), Collider(sphere(9.0))
    assert intersects(a, b)
    assert penetration_depth(a, b) == pytest.approx(1.0, abs=0.01)


def test_depth_inside_a_sphere():
    points = np.array([[0, 0, 0], [3.0, 0, 0], [7.0, 0, 0]])
    np.testing.assert_allclose(depth_inside(points, sphere()), [5.0, 2.0, 0.0], atol=0.02)


@settings(max_examples=15, deadline=None)
@given(transform=rigid_transforms())
def test_queries_are_invariant_under_a_rigid_motion(transform):
    a, b = Collider(sphere()), Collider(sphere(9.0))
    moved_a = Collider(sphere().apply_transform(transform))
    moved_b = Collider(sphere(9.0).apply_transform(transform))
    assert penetration_depth(moved_a, moved_b) == pytest.approx(penetration_depth(a, b), abs=1e-6)
    # Moving the objects by a transform at query time is the same as moving the meshes.
    assert penetration_depth(a, b, transform, transform) == pytest.approx(
        penetration_depth(a, b), abs=1e-6
    )


def test_closest_points_match_an_exhaustive_search():
    # trimesh's closest_point tests every face near each point; ours only those around the
    # nearest vertices, which must give the same answer within the query distance.
    from vsurgery.geometry.collision import closest_points

    surface = trimesh.creation.capsule(height=8.0, radius=3.0, count=[24, 24])
    rng = np.random.default_rng(7)
    points = rng.uniform(-8, 8, size=(2000, 3))
    exact, exact_distance, _ = trimesh.proximity.closest_point(surface, points)
    near = closest_points(surface, points, max_distance=3.0)
    within = exact_distance <= 3.0
    assert within.sum() > 300
    np.testing.assert_allclose(near.distance[within], exact_distance[within], atol=1e-9)
    np.testing.assert_allclose(near.points[within], exact[within], atol=1e-9)
    assert np.all(np.isinf(near.distance[~within]))


def test_closest_points_follow_a_mesh_changed_in_place():
    from vsurgery.geometry.collision import closest_points

    # The faces' search trees are kept on the mesh; changing it drops them.
    box = trimesh.creation.box(extents=[2.0, 2.0, 2.0])
    point = np.array([[3.0, 0.0, 0.0]])
    assert closest_points(box, point).distance[0] == pytest.approx(2.0)
    box.vertices = box.vertices * 2.0
    assert closest_points(box, point).distance[0] == pytest.approx(1.0)


def test_coarse_bars_crossing_overlap_by_their_thickness():
    # Two bars cross like a plus sign, no vertex of either inside the other: the vertices
    # see no overlap, the solid they share is [-2, 2] x [-2, 2] x [-1.5, 1.5], whose faces
    # x = +-2 (the second bar's) lie 2 mm deep in the first (its sides y = +-2).
    a = Collider(trimesh.creation.box(bounds=[[-10, -2, -2], [10, 2, 2]]))
    b = Collider(trimesh.creation.box(bounds=[[-2, -10, -1.5], [2, 10, 1.5]]))
    assert penetration_depth(a, b) == 0.0
    assert overlap_depth(a, b, resolution=0.5) == pytest.approx(2.0, abs=1e-9)


def test_a_sphere_wholly_inside_another_overlaps_by_its_depth():
    # A 2 mm sphere at x = 1 inside an 8 mm one about the origin: its point nearest the
    # centre, (-1, 0, 0), is 8 - 1 = 7 mm inside (less the outer sphere's faceting).
    outer = trimesh.creation.icosphere(subdivisions=4, radius=8.0)
    inner = trimesh.creation.icosphere(subdivisions=3, radius=2.0).apply_translation([1, 0, 0])
    a, b = Collider(outer), Collider(inner)
    assert penetration_depth(a, b) == 0.0  # the surfaces do not cross
    assert overlap_depth(a, b, resolution=0.5) == pytest.approx(7.0, abs=0.02)
    assert overlap_depth(b, a, resolution=0.5) == pytest.approx(7.0, abs=0.02)


def test_overlap_depth_of_spheres_is_the_overlap_and_zero_apart():
    # Two 5 mm spheres 8 mm apart overlap by 2 mm; 10.5 mm apart they do not touch.
    assert overlap_depth(Collider(sphere()), Collider(sphere(8.0)), 0.5) == pytest.approx(
        2.0, abs=0.01
    )
    assert overlap_depth(Collider(sphere()), Collider(sphere(10.5)), 0.5) == 0.0


def test_segment_distances_match_a_dense_sampling():
    rng = np.random.default_rng(3)
    p0, p1, q0, q1 = (rng.normal(size=(40, 3)) * 5 for _ in range(4))
    t = np.linspace(0, 1, 401)
    for i in range(40):
        a = p0[i] + np.outer(t, p1[i] - p0[i])
        b = q0[i] + np.outer(t, q1[i] - q0[i])
        brute = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
        got = segment_distances(p0[i : i + 1], p1[i : i + 1], q0[i : i + 1], q1[i : i + 1])[0]
        assert got <= brute + 1e-9 and got == pytest.approx(brute, abs=0.05)
