"""Distance fields and the surfaces extracted from them, signed positive inside."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.geometry.collision import signed_distance
from vsurgery.geometry.fields import banded_signed_distance, surface_from_field

RADIUS = 5.0


def test_the_banded_and_the_exact_signed_distance_agree_in_sign_and_value():
    cube = trimesh.creation.box(extents=[2 * RADIUS] * 3)
    # On the x axis the nearest face is the one at x = 5: the distance is 5 - |x|.
    points = np.array([[0.0, 0, 0], [4.0, 0, 0], [4.9, 0, 0], [5.3, 0, 0], [9.0, 0, 0]])
    banded = banded_signed_distance(cube, points, band=2.0)
    np.testing.assert_allclose(banded, [2.0, 1.0, 0.1, -0.3, -2.0], atol=1e-9)
    np.testing.assert_allclose(signed_distance(cube, points), [5.0, 1.0, 0.1, -0.3, -4.0])


def test_a_field_positive_inside_gives_the_solid_where_it_is_above_the_level():
    spacing = 0.25
    axis = np.arange(-7.0, 7.0 + spacing / 2, spacing)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    field = RADIUS - np.sqrt(x**2 + y**2 + z**2)  # the sphere's signed distance
    mesh = surface_from_field(field, np.full(3, axis[0]), spacing, level=1.0, smoothing=0)
    # The level 1 mm inside the sphere: a closed outward sphere of radius 4 (marching
    # cubes cuts chords of the grid, so its volume is a little short of 4/3 pi 4^3).
    assert mesh.is_volume and mesh.volume > 0
    assert mesh.volume == pytest.approx(4.0 / 3.0 * np.pi * 4.0**3, rel=0.01)
    np.testing.assert_allclose(np.linalg.norm(mesh.vertices, axis=1), 4.0, atol=0.02)
