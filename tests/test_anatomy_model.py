"""The Anatomy data model on two spheres, whose gaps and joint surfaces are analytic."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from vsurgery_wrist.region import WRIST

from vsurgery.anatomy import AnatomicalFrame, Anatomy
from vsurgery.errors import AnatomyError
from vsurgery.geometry.transforms import rigid, rotation_about

R = 5.0  # sphere radius, mm
D = 11.0  # centre distance, mm: a 1 mm gap on the axis


def sphere(centre) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=R).apply_translation(centre)


FRAME = AnatomicalFrame(
    origin=[0, 0, 0], distal=[1, 0, 0], radial=[0, 1, 0], dorsal=[0, 0, 1], side="right"
)


@pytest.fixture(scope="module")
def spheres() -> Anatomy:
    """A 'lunate' at the origin and a 'capitate' 11 mm distal of it, bones of the wrist."""
    return Anatomy.from_surfaces(
        {"lunate": sphere([0, 0, 0]), "capitate": sphere([D, 0, 0])}, frame=FRAME, region=WRIST
    )


def analytic_gap(points: np.ndarray) -> np.ndarray:
    """Distance from points to the capitate sphere, mm."""
    return np.linalg.norm(points - [D, 0, 0], axis=1) - R


def test_the_joint_and_its_gap_map(spheres):
    joint = spheres.joint("capitate", "lunate")
    assert joint.name == "lunate-capitate" and joint.kind == "midcarpal"
    assert joint.min_gap == pytest.approx(D - 2 * R, abs=0.03)  # at face centres, not the poles
    lunate = spheres.bone("lunate").mesh
    surface = joint.surface("lunate")
    centres = lunate.triangles_center[surface.faces]
    # Face centres lie inside the true sphere by the chord's sagitta (< 0.01 mm here).
    np.testing.assert_allclose(surface.gap, analytic_gap(centres), atol=0.01)


def test_the_joint_surface_is_the_analytic_cap(spheres):
    # A point of the lunate at polar angle t from the axis is in the joint surface while its
    # gap is under 3 mm and the direction to the capitate is within 60 deg of its normal.
    t = np.radians(np.linspace(0, 90, 90001))
    point = R * np.column_stack([np.cos(t), np.sin(t), 0 * t])
    towards = np.array([D, 0, 0]) - point
    angle = np.arccos(np.einsum("ij,ij->i", towards, point / R) / np.linalg.norm(towards, axis=1))
    inside = (analytic_gap(point) <= 3.0) & (angle <= np.radians(60.0))
    t_max = t[inside].max()
    cap = 2 * np.pi * R**2 * (1 - np.cos(t_max))
    area = spheres.joint("lunate", "capitate").surface("lunate").area
    assert area == pytest.approx(cap, rel=0.05)


def test_moving_a_bone_moves_its_landmarks_and_rejoins(spheres):
    moved = spheres.transform_bone("capitate", rigid(translation=[0.5, 0, 0]))
    assert moved.joint("lunate", "capitate").min_gap == pytest.approx(1.5, abs=0.03)
    np.testing.assert_allclose(
        moved.bone("capitate").landmarks.centroid, [D + 0.5, 0, 0], atol=1e-6
    )
    # The original is untouched.
    assert spheres.joint("lunate", "capitate").min_gap == pytest.approx(1.0, abs=0.03)
    np.testing.assert_allclose(spheres.bone("capitate").landmarks.centroid, [D, 0, 0], atol=1e-6)


def test_a_rotation_about_the_centroid_keeps_the_centroid_and_turns_the_axes(spheres):
    turn = rotation_about([0, 0, 1], 30.0, [D, 0, 0])
    before = spheres.bone("capitate").landmarks
    after = spheres.transform_bone("capitate", turn).bone("capitate").landmarks
    np.testing.assert_allclose(after.centroid, before.centroid, atol=1e-9)
    np.testing.assert_allclose(after.inertia_axes, before.inertia_axes @ turn[:3, :3].T, atol=1e-9)


def test_moving_apart_removes_the_joint(spheres):
    apart = spheres.transform_bone("capitate", rigid(translation=[5.0, 0, 0]))
    assert apart.joints == ()
    with pytest.raises(AnatomyError, match="no joint between lunate and capitate"):
        apart.joint("lunate", "capitate")


def test_removing_a_bone_removes_its_joints(spheres):
    alone = spheres.without_bone("capitate")
    assert alone.names == ("lunate",) and alone.joints == ()
    with pytest.raises(AnatomyError, match="no 'capitate'; it has lunate"):
        alone.bone("capitate")


def test_replacing_a_surface_measures_it_anew(spheres):
    bigger = sphere([D + 1.0, 0, 0]).apply_scale(1.0)
    changed = spheres.with_surface("capitate", bigger)
    assert changed.bone("capitate").volume == pytest.approx(spheres.bone("capitate").volume)
    np.testing.assert_allclose(
        changed.bone("capitate").landmarks.centroid, [D + 1, 0, 0], atol=1e-6
    )
    assert changed.joint("lunate", "capitate").min_gap == pytest.approx(2.0, abs=0.03)


def test_bones_and_their_meshes_are_read_only(spheres):
    bone = spheres.bone("lunate")
    with pytest.raises(ValueError, match="read-only"):
        bone.vertices[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        bone.mesh.vertices[0, 0] = 1.0
    with pytest.raises(AnatomyError, match="proper rigid transform"):
        bone.transformed(np.diag([-1.0, 1, 1, 1]))


def test_a_mirrored_anatomy_is_a_left_wrist_with_outward_bones(spheres):
    shifted = spheres.transform_bone("capitate", rigid(translation=[0, 2.0, 0]))
    left = shifted.mirrored()
    assert left.side == "left"
    np.testing.assert_allclose(left.frame.radial, [0, -1, 0])
    for bone in left:
        assert bone.volume == pytest.approx(shifted.bone(bone.name).volume)  # positive: outward
    np.testing.assert_allclose(left.bone("capitate").landmarks.centroid, [D, -2.0, 0], atol=1e-9)
    # In anatomical coordinates the two sides read the same.
    np.testing.assert_allclose(
        left.frame.to_local(left.bone("capitate").landmarks.centroid[None]),
        shifted.frame.to_local(shifted.bone("capitate").landmarks.centroid[None]),
        atol=1e-9,
    )
    assert left.joint("lunate", "capitate").min_gap == pytest.approx(
        shifted.joint("lunate", "capitate").min_gap
    )


def test_a_frame_must_match_its_side():
    with pytest.raises(AnatomyError, match="left wrist, but side is 'right'"):
        AnatomicalFrame(
            origin=[0, 0, 0], distal=[1, 0, 0], radial=[0, -1, 0], dorsal=[0, 0, 1], side="right"
        )


def test_a_bone_given_twice_or_misnamed_is_refused(spheres):
    lunate = spheres.bone("lunate")
    with pytest.raises(AnatomyError, match="given twice: lunate"):
        Anatomy(bones=(lunate, lunate), frame=FRAME)
    with pytest.raises(AnatomyError, match="bone name 'Sesamoid R': expected lower-case"):
        replace(lunate, name="Sesamoid R")
    # Any region's bones: the core knows no list of them.
    assert replace(lunate, name="sesamoid").name == "sesamoid"


def test_bones_of_no_known_region_keep_their_order_through_a_change(spheres):
    a, b = spheres.bone("lunate"), spheres.bone("capitate")
    boxes = Anatomy(bones=(replace(b, name="box-b"), replace(a, name="box-a")), frame=FRAME)
    assert boxes.names == ("box-b", "box-a")
    moved = boxes.transform_bone("box-b", rigid(np.eye(3), [0.0, 0.0, 1.0]))
    assert moved.names == ("box-b", "box-a")


def test_bones_at_one_place_give_no_frame_and_say_why():
    # Once a division by zero: a RuntimeWarning, then a frame of NaN.
    from vsurgery_wrist.frame import derive_frame

    centroids = {name: np.zeros(3) for name in ("lunate", "capitate", "trapezium", "hamate")}
    with pytest.raises(AnatomyError, match="the lunate's and the capitate's centres of volume"):
        derive_frame(centroids, {}, side="right")
    centroids["capitate"] = np.array([0.0, 0.0, 10.0])
    with pytest.raises(AnatomyError, match="the hamate's and the trapezium's centres of volume"):
        derive_frame(centroids, {}, side="right")


def test_a_scaled_anatomy_is_a_smaller_or_larger_patient(spheres):
    small = spheres.scaled(0.9)
    # Every length about the frame's origin scales: volumes by 0.9^3, the joint's gaps and
    # the landmarks with it; axes keep their directions, moments of inertia go as 0.9^5.
    for bone in small:
        original = spheres.bone(bone.name)
        assert bone.volume == pytest.approx(0.729 * original.volume, rel=1e-9)
        np.testing.assert_allclose(bone.landmarks.centroid, 0.9 * original.landmarks.centroid)
        np.testing.assert_allclose(bone.landmarks.inertia_axes, original.landmarks.inertia_axes)
        np.testing.assert_allclose(
            bone.landmarks.inertia_moments, 0.9**5 * original.landmarks.inertia_moments
        )
    joint, before = small.joint("lunate", "capitate"), spheres.joint("lunate", "capitate")
    assert joint.min_gap == pytest.approx(0.9 * before.min_gap, rel=1e-9)  # 0.9 mm
    # The patches stay the same faces; found anew on the scaled bones they would be too.
    found = small.with_joints_recomputed().joint("lunate", "capitate")
    for surface in joint.surfaces:
        np.testing.assert_array_equal(surface.faces, found.surface(surface.bone).faces)
        np.testing.assert_allclose(surface.gap, found.surface(surface.bone).gap, atol=1e-9)
        assert surface.area == pytest.approx(found.surface(surface.bone).area, rel=1e-9)
    assert small.metadata["scale"] == 0.9 and "scaled by 0.9" in str(small.log[-1])
    with pytest.raises(AnatomyError, match="scale factor must be positive"):
        spheres.scaled(0.0)
