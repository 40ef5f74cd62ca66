"""Least-squares fits: a sphere through points of a cap, as a joint surface gives them."""

from __future__ import annotations

import numpy as np
import pytest

from vsurgery.geometry.fitting import sphere_centre


def test_the_sphere_through_a_cap_of_a_sphere_is_that_sphere():
    # A 60 deg cap of a sphere of radius 9 mm about (4, -2, 7) mm: the points lie on it
    # exactly, so the algebraic fit returns its centre and radius (to round-off).
    rng = np.random.default_rng(5)
    polar = np.arccos(rng.uniform(np.cos(np.radians(60.0)), 1.0, 200))
    azimuth = rng.uniform(0.0, 2.0 * np.pi, 200)
    unit = np.column_stack(
        [np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)]
    )
    centre, radius = sphere_centre(np.array([4.0, -2.0, 7.0]) + 9.0 * unit)
    np.testing.assert_allclose(centre, [4.0, -2.0, 7.0], atol=1e-9)
    assert radius == pytest.approx(9.0, abs=1e-9)
