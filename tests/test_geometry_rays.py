"""Rays cast against closed surfaces: the exact stretches inside each surface."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.geometry.rays import Crossing, bone_paths, first_crossings


def two_blocks() -> dict[str, trimesh.Trimesh]:
    """A 10 mm block above a 12 mm block, 1 mm apart: z in [-10, 0] and [-23, -11]."""
    upper = trimesh.creation.box(extents=[20, 20, 10]).apply_translation([0, 0, -5])
    lower = trimesh.creation.box(extents=[20, 20, 12]).apply_translation([0, 0, -17])
    return {"lunate": upper, "triquetrum": lower}


def test_bone_paths_are_the_exact_stretches_inside_each_surface():
    [path] = bone_paths(two_blocks(), np.array([[0.0, 0.0, 2.0]]), np.array([[0.0, 0.0, -1.0]]))
    assert path == [Crossing("lunate", 2.0, 12.0), Crossing("triquetrum", 13.0, 25.0)]


def test_a_trajectory_that_starts_inside_a_bone_enters_it_at_zero():
    [path] = bone_paths(two_blocks(), np.array([[1.0, 1.0, -4.0]]), np.array([[0, 0, -1.0]]))
    assert path[0] == Crossing("lunate", 0.0, 6.0)


def test_first_crossings_are_the_first_stretch_of_each_path():
    blocks = two_blocks()
    starts = np.array([[0.0, 0.0, 2.0], [1.0, 1.0, -4.0], [0.0, 0.0, -10.5], [30.0, 0, 0]])
    axes = np.tile([0.0, 0.0, -1.0], (4, 1))
    bone, enter, leave = first_crossings(blocks, starts, axes)
    # Above the lunate; inside it; in the 1 mm gap between the two; beside both.
    np.testing.assert_array_equal(bone, [0, 0, 1, -1])
    np.testing.assert_allclose(enter[:3], [2.0, 0.0, 0.5])
    np.testing.assert_allclose(leave[:3], [12.0, 6.0, 12.5])
    for k, path in enumerate(bone_paths(blocks, starts, axes)[:3]):
        assert (path[0].enter, path[0].exit) == pytest.approx((enter[k], leave[k]))
