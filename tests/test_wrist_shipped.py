"""The shipped wrist against the myo-sim reference figures (tests/data/myo_sim_reference.json,
measured with trimesh on the assembled model at its reference pose)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from vsurgery_wrist import myosim
from vsurgery_wrist.frame import derive_frame
from vsurgery_wrist.names import CARPALS, FOREARM, METACARPALS

REFERENCE = json.loads((Path(__file__).parent / "data" / "myo_sim_reference.json").read_text())
BONES = {
    (f"mc{k[-1]}" if k.startswith("metacarpal") else k): v for k, v in REFERENCE["bones"].items()
}
CLOSED = [name for name, ref in BONES.items() if ref["volume_mm3"] is not None]
MODEL = [name for name in BONES if name not in FOREARM]  # myo-sim's radius and ulna are not used


def test_every_bone_is_there_and_closed(shipped_wrist):
    assert set(shipped_wrist.names) == set(FOREARM + CARPALS + METACARPALS)
    for bone in shipped_wrist:
        assert bone.mesh.is_volume, bone.name  # closed, manifold, outward, positive volume


def test_placements_match_the_model(shipped_wrist):
    placed = myosim.read_wrist()
    assert sorted(placed) == sorted(MODEL)
    for name, surface in placed.items():
        np.testing.assert_allclose(
            surface.placement[:3, 3], BONES[name]["translation_mm"], atol=1e-9
        )


@pytest.mark.parametrize("name", CLOSED)
def test_volumes_centroids_bounds_match_the_reference(shipped_wrist, name):
    bone, ref = shipped_wrist.bone(name), BONES[name]
    assert bone.volume == pytest.approx(ref["volume_mm3"], abs=0.1)  # reference to 0.1 mm^3
    np.testing.assert_allclose(bone.landmarks.centroid, ref["center_of_volume_mm"], atol=0.01)
    np.testing.assert_allclose(bone.mesh.bounds, ref["bounds_mm"], atol=0.01)
    assert len(bone.faces) == ref["faces"]


def test_the_pisiform_is_repaired_in_place(shipped_wrist):
    pisiform = shipped_wrist.bone("pisiform")
    # Closing 13 holes of 0.7 to 1.2 mm and dropping 28 loose faces keeps the stored
    # pieces' volume (356.0 mm^3) and extent.
    assert pisiform.volume == pytest.approx(356.0, rel=0.01)
    np.testing.assert_allclose(pisiform.mesh.bounds, BONES["pisiform"]["bounds_mm"], atol=0.05)
    repairs = [n for n in shipped_wrist.log if n.bone == "pisiform" and n.kind == "repair"]
    assert len(repairs) == 2


# Joints of the reference study's wrist and, for each, the narrowest gap the model has, mm.
EXPECTED_JOINTS = {
    ("scaphoid", "lunate"): "intercarpal",
    ("lunate", "triquetrum"): "intercarpal",
    ("scaphoid", "capitate"): "midcarpal",
    ("lunate", "capitate"): "midcarpal",
    ("triquetrum", "hamate"): "midcarpal",
    ("capitate", "hamate"): "intercarpal",
    ("trapezium", "trapezoid"): "intercarpal",
    ("trapezoid", "capitate"): "intercarpal",
    ("triquetrum", "pisiform"): "intercarpal",
    ("trapezium", "mc1"): "carpometacarpal",
    ("trapezoid", "mc2"): "carpometacarpal",
    ("hamate", "mc4"): "carpometacarpal",
    ("hamate", "mc5"): "carpometacarpal",
}


@pytest.mark.parametrize(("pair", "kind"), EXPECTED_JOINTS.items())
def test_joints_are_found_with_their_gaps(shipped_wrist, pair, kind):
    joint = shipped_wrist.joint(*pair)
    assert joint.kind == kind
    # NOTES.md: carpal-to-carpal gaps of the model are 0.2 to 1.3 mm; the CMC joints of the
    # thumb and the ring finger are wider (1.6 mm).
    assert 0.15 <= joint.min_gap <= 1.7
    for surface in joint.surfaces:
        assert 20.0 <= surface.area <= 200.0  # mm^2: a carpal facet is 0.2 to 2 cm^2
        assert surface.gap.max() <= shipped_wrist.joint_settings.max_gap


def test_the_frame_read_from_the_hand_alone_agrees_with_the_model(shipped_wrist):
    hand = [b for b in shipped_wrist if b.name not in FOREARM]  # mc3 gives distal
    derived = derive_frame(
        {b.name: b.landmarks.centroid for b in hand},
        {b.name: b.landmarks.long_axis for b in hand if b.landmarks.long_axis is not None},
    )
    assert derived.side == shipped_wrist.side == "right"
    for axis in ("distal", "radial", "dorsal"):
        cosine = getattr(derived, axis) @ getattr(shipped_wrist.frame, axis)
        # mc3 leans 7 deg dorsally from the forearm axis at the model's reference pose.
        assert np.degrees(np.arccos(cosine)) < 10.0, axis


def test_metacarpal_primary_axes_point_distally(shipped_wrist):
    distal = shipped_wrist.frame.distal
    for name in METACARPALS:
        landmarks = shipped_wrist.bone(name).landmarks
        # mc1 (the thumb) diverges by about 36 deg, the others by under 15 deg.
        assert landmarks.long_axis @ distal > (0.8 if name == "mc1" else 0.96), name
        length = np.linalg.norm(landmarks.points["distal_end"] - landmarks.points["proximal_end"])
        bounds_length = BONES[name]["bounds_mm"][1][1] - BONES[name]["bounds_mm"][0][1]
        assert length == pytest.approx(bounds_length, rel=0.15), name


def test_the_left_wrist_mirrors_the_right(shipped_wrist, installed_registry):
    from vsurgery.anatomy import load_anatomy

    left = load_anatomy("wrist-left", installed_registry)
    assert left.side == "left"
    derived = derive_frame(
        {b.name: b.landmarks.centroid for b in left},
        {b.name: b.landmarks.long_axis for b in left if b.landmarks.long_axis is not None},
    )
    assert derived.side == "left"
    right_local = shipped_wrist.frame.to_local(
        np.array([b.landmarks.centroid for b in shipped_wrist])
    )
    left_local = left.frame.to_local(np.array([b.landmarks.centroid for b in left]))
    np.testing.assert_allclose(left_local, right_local, atol=1e-9)
    assert [j.name for j in left.joints] == [j.name for j in shipped_wrist.joints]


# The synthesised distal forearm (vsurgery_wrist.forearm) with its default shape.
@pytest.mark.parametrize(
    ("pair", "kind", "gap"),
    [
        (("radius", "scaphoid"), "radiocarpal", 1.6),  # twice the 0.8 mm cartilage
        (("radius", "lunate"), "radiocarpal", 1.6),
        (("ulna", "lunate"), "ulnocarpal", 2.0),  # the TFCC's disc
        (("ulna", "triquetrum"), "ulnocarpal", 2.5),  # the disc thickens ulnarly
        (("radius", "ulna"), "radioulnar", 1.6),  # DRUJ: two cartilage layers
    ],
)
def test_the_forearm_follows_the_carpus_at_the_set_gap(shipped_wrist, pair, kind, gap):
    joint = shipped_wrist.joint(*pair)
    assert joint.kind == kind
    for surface in joint.surfaces:
        # The carved surface is the carpal grown by the gap; smoothing and decimation move
        # it by under 0.1 mm, and the patch's rim (up to the 3 mm limit) lifts the mean.
        assert np.percentile(surface.gap, 10) == pytest.approx(gap, abs=0.1)
        assert joint.min_gap >= gap - 0.1
        # The triquetrum meets the head over its proximal-ulnar corner only.
        assert surface.area >= (10.0 if "triquetrum" in pair else 20.0)


def test_the_forearm_sizes_are_those_of_an_adult_wrist(shipped_wrist):
    sizes = shipped_wrist.metadata["forearm_sizes"]
    # Radiographic norms (Goldfarb et al., Radiology 219 (2001) 11-28): radial inclination
    # 22 deg (13 to 30), palmar tilt 11 deg (1 to 21), radial height 11 mm (8 to 18); the
    # shape's own 22 and 11 deg come out within 2 deg: the lips are where the carved fossae
    # meet the rim, not the rim plane itself.
    assert 13.0 <= sizes["radial_inclination_deg"] <= 30.0
    assert sizes["radial_inclination_deg"] == pytest.approx(22.0, abs=2.0)
    assert 1.0 <= sizes["palmar_tilt_deg"] <= 21.0
    assert sizes["palmar_tilt_deg"] == pytest.approx(11.0, abs=2.0)
    # Lister's tubercle 2 to 6 mm high (Clement et al., J Hand Surg Am 33 (2008) 1716).
    assert 2.0 <= sizes["lister_height_mm"] <= 6.0
    # Ulnar styloid 5.0 to 5.2 mm long on average in 100 dry ulnae (Singapore Med J 52
    # (2011) 673); a shaft narrower than the head.
    assert 3.0 <= sizes["ulnar_styloid_length_mm"] <= 7.0
    assert sizes["ulna_shaft_diameter_mm"] <= 0.8 * sizes["ulnar_head_diameter_mm"]
    # Distal radius 25 to 33 mm wide and 17 to 22 mm deep, distal shaft 14 to 18 x 10 to
    # 13 mm, ulnar head 15 to 19 mm, ulnar variance within +-3 mm; the shaft runs 50 mm
    # from the lunate fossa.
    assert 8.0 <= sizes["radial_height_mm"] <= 14.0
    assert 25.0 <= sizes["radius_distal_width_mm"] <= 33.0
    assert 17.0 <= sizes["radius_distal_depth_mm"] <= 22.0
    assert 14.0 <= sizes["radius_shaft_width_mm"] <= 18.0
    assert 10.0 <= sizes["radius_shaft_depth_mm"] <= 13.0
    assert 15.0 <= sizes["ulnar_head_diameter_mm"] <= 19.0
    assert abs(sizes["ulnar_variance_mm"]) <= 3.0
    assert 55.0 <= sizes["radius_length_mm"] <= 70.0


def test_the_forearm_is_closed_smooth_and_clear_of_the_carpus(shipped_wrist):
    from vsurgery.geometry.collision import Collider, intersects

    for name in FOREARM:
        bone = shipped_wrist.bone(name)
        assert bone.mesh.is_volume
        assert bone.mesh.edges_unique_length.max() <= 2.0 + 1e-9  # twice the 1 mm target
        # Smooth: neighbouring faces turn by under 30 deg everywhere but the proximal cut.
        angles = np.degrees(bone.mesh.face_adjacency_angles)
        assert np.percentile(angles, 99) < 30.0
        collider = Collider(bone.mesh)
        for other in shipped_wrist:
            if other.name != name:
                assert not intersects(collider, Collider(other.mesh)), (name, other.name)


def test_the_radius_gives_the_forearm_axis(shipped_wrist):
    radius = shipped_wrist.bone("radius").landmarks
    # The shaft is built along the model's forearm axis.
    assert np.degrees(np.arccos(radius.long_axis @ shipped_wrist.frame.distal)) < 2.0
    derived = derive_frame(
        {b.name: b.landmarks.centroid for b in shipped_wrist},
        {
            b.name: b.landmarks.long_axis
            for b in shipped_wrist
            if b.landmarks.long_axis is not None
        },
    )
    for axis in ("distal", "radial", "dorsal"):
        cosine = getattr(derived, axis) @ getattr(shipped_wrist.frame, axis)
        assert np.degrees(np.arccos(min(cosine, 1.0))) < 3.0, axis
    styloid = shipped_wrist.frame.to_local(radius.points["radial_styloid"][None])[0]
    lunate_fossa = shipped_wrist.frame.to_local(radius.points["lunate_fossa"][None])[0]
    assert styloid[0] > lunate_fossa[0] + 8.0  # the styloid reaches distally
    assert styloid[1] > lunate_fossa[1] + 15.0  # on the radial side


def test_the_forearm_follows_its_shape_parameters(shipped_wrist, installed_registry):
    from vsurgery_wrist.forearm import ForearmShape

    from vsurgery.anatomy import load_anatomy

    # A coarse build (1 mm grid, 1.5 mm edges) with 1 mm cartilage and a 40 mm shaft.
    shape = ForearmShape(
        cartilage_mm=1.0, shaft_length_mm=40.0, spacing_mm=1.0, target_edge_mm=1.5
    )
    wrist = load_anatomy("wrist", installed_registry, forearm_shape=shape)
    for carpal in ("scaphoid", "lunate"):
        joint = wrist.joint("radius", carpal)
        # Twice the cartilage; the coarse surface's chords cut up to 0.2 mm into the gap.
        assert np.percentile(joint.surface("radius").gap, 10) == pytest.approx(2.0, abs=0.15)
        assert joint.min_gap >= 2.0 - 0.25
    default = shipped_wrist.metadata["forearm_sizes"]["radius_length_mm"]
    assert wrist.metadata["forearm_sizes"]["radius_length_mm"] == pytest.approx(
        default - 10.0, abs=0.5
    )
    assert wrist.metadata["forearm_shape"]["cartilage_mm"] == 1.0


def test_the_radius_has_its_landmarks_where_a_surgeon_finds_them(shipped_wrist):
    frame = shipped_wrist.frame
    radius = shipped_wrist.bone("radius")
    local = {k: frame.to_local(v[None])[0] for k, v in radius.landmarks.points.items()}
    # Lister's tubercle: on the dorsal cortex, proximal of the rim, between the radial
    # styloid and the ulnar border (its crest 46 % of the width from the ulnar border),
    # radial of the lunate fossa.
    tubercle, rim, fossa = local["listers_tubercle"], local["dorsal_rim"], local["lunate_fossa"]
    assert tubercle[2] > rim[2]  # it stands out dorsally beyond the rim
    assert 5.0 <= rim[0] - tubercle[0] <= 20.0
    assert fossa[1] < tubercle[1] < local["radial_styloid"][1]
    # The dorsal lip of the lunate fossa stands above its floor (the fossa holds the lunate).
    assert rim[0] - fossa[0] >= 2.0
    assert rim[2] > frame.to_local(shipped_wrist.bone("lunate").landmarks.centroid[None])[0, 2]


def test_the_sigmoid_notch_faces_the_ulnar_head(shipped_wrist):
    radius, ulna = shipped_wrist.bone("radius"), shipped_wrist.bone("ulna")
    notch = shipped_wrist.joint("radius", "ulna").surface("radius")
    normals = np.asarray(radius.mesh.face_normals)[notch.faces]
    areas = np.asarray(radius.mesh.area_faces)[notch.faces]
    facing = trimesh.unitize((normals * areas[:, None]).sum(axis=0))
    # The notch's mean normal points ulnarly, at the head's centre (within 30 deg).
    assert facing @ -shipped_wrist.frame.radial > np.cos(np.radians(30.0))
    centres = np.asarray(radius.mesh.triangles_center)[notch.faces]
    to_head = trimesh.unitize(ulna.landmarks.points["head_centre"] - centres.mean(axis=0))
    assert facing @ to_head > np.cos(np.radians(30.0))


def test_the_ulnar_head_has_its_fovea_and_styloid(shipped_wrist):
    frame = shipped_wrist.frame
    ulna = shipped_wrist.bone("ulna")
    local = frame.to_local(ulna.vertices)
    points = {k: frame.to_local(v[None])[0] for k, v in ulna.landmarks.points.items()}
    fovea, styloid, centre = points["fovea"], points["ulnar_styloid"], points["head_centre"]
    # The styloid on the dorsal-ulnar side of the head; the fovea at its base, towards the
    # head's centre: a pit at least 0.8 mm deep below the pole around it (the concave type
    # of 3D CT studies is 0.8 mm deep or more).
    assert styloid[1] < centre[1] and styloid[2] > centre[2]
    assert np.linalg.norm(fovea[1:] - centre[1:]) < np.linalg.norm(styloid[1:] - centre[1:])
    radial = np.hypot(local[:, 1] - fovea[1], local[:, 2] - fovea[2])
    pit = local[radial < 1.0, 0].max()
    ring = local[(radial > 3.5) & (radial < 4.5), 0]
    assert np.median(ring) - pit >= 0.8
