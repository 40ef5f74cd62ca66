"""Cartilage layers: closed shells of the joint surfaces, of the study's thicknesses where the
joint space holds them (fitted to it where it does not), with smooth edges, cut by reamers
along their surface."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from vsurgery_wrist.region import WRIST

from vsurgery.anatomy import AnatomicalFrame, Anatomy
from vsurgery.errors import InputError
from vsurgery.geometry.boolean import to_manifold
from vsurgery.geometry.collision import Collider, closest_points, intersects
from vsurgery.geometry.patches import SNAP, boundary_neighbours
from vsurgery.surgery.state.cartilage import (
    LAYER_CLEARANCE_MM,
    CartilageSpec,
    cartilage_layers,
    extrude_shell,
    overlap_fractions,
)

FIXED = CartilageSpec(mode="fixed")


def test_a_flat_patch_extrudes_into_a_closed_slab_of_area_times_thickness():
    grid = trimesh.creation.box(extents=[10, 10, 1])
    top = grid.faces[grid.face_normals[:, 2] > 0.9]  # the two triangles of the top face
    used, local = np.unique(top, return_inverse=True)
    vertices = grid.vertices[used]
    shell = extrude_shell(
        vertices, local.reshape(-1, 3), np.tile([0, 0, 1.0], (4, 1)), np.full(4, 0.7)
    )
    assert shell.is_watertight and shell.is_winding_consistent
    assert shell.volume == pytest.approx(10 * 10 * 0.7, rel=1e-12)


def test_fixed_layers_of_the_shipped_wrist_are_closed_and_of_the_study_thickness(shipped_wrist):
    layers = cartilage_layers(shipped_wrist, FIXED)
    # Two layers per joint of a kind that carries cartilage (intermetacarpal and
    # radioulnar contacts do not).
    joints = [j for j in shipped_wrist.joints if j.kind in shipped_wrist.region.cartilage_joints]
    assert len(layers) == 2 * len(joints)
    for layer in layers:
        assert layer.mesh.is_watertight and layer.mesh.volume > 0
        to_manifold(layer.mesh, layer.joint)  # a manifold3d solid, ready for booleans
        expected = 0.8 if layer.kind in ("radiocarpal", "ulnocarpal") else 0.7
        assert layer.mean_thickness == pytest.approx(expected, rel=1e-12)
    # Extruded along the normals, a layer's volume is its area x thickness, give or take
    # the surface's curvature (convex patches gain, concave ones lose): within 10% in all.
    nominal = sum(layer.area * layer.mean_thickness for layer in layers)
    assert sum(layer.volume for layer in layers) == pytest.approx(nominal, rel=0.1)


def test_gap_adaptive_layers_take_half_the_local_gap(shipped_wrist):
    spec = CartilageSpec(mode="gap-adaptive", minimum=0.3, maximum=1.2)
    layers = cartilage_layers(shipped_wrist, spec)
    joint = shipped_wrist.joint("radius", "lunate")
    [lunate] = [l for l in layers if l.joint == joint.name and l.bone == "lunate"]
    # Half the radiolunate gap (about 1.75 mm): each side 0.88 mm, and the two meet.
    assert lunate.mean_thickness == pytest.approx(0.5 * joint.mean_gap, rel=0.1)
    fixed = cartilage_layers(shipped_wrist, FIXED)
    overlaps = overlap_fractions(fixed, shipped_wrist.meshes())
    # 2 x 0.8 mm fills the synthesised radius's 1.6 mm joint space and more where it
    # narrows: the lunate's layer reaches into the radius's over a third of its area.
    [(overlap, _)] = [
        (o, l)
        for o, l in zip(overlaps, fixed, strict=True)
        if l.joint == joint.name and l.bone == "lunate"
    ]
    assert overlap > 0.3


def _two_spheres(distance: float) -> Anatomy:
    """A 'lunate' and a 'capitate' of 5 mm radius, `distance` mm apart (centre to centre):
    a midcarpal joint whose gap at angle theta from the axis is analytic."""
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=5.0)
    frame = AnatomicalFrame(
        origin=[0, 0, 0], distal=[1, 0, 0], radial=[0, 1, 0], dorsal=[0, 0, 1], side="right"
    )
    return Anatomy.from_surfaces(
        {"lunate": sphere.copy(), "capitate": sphere.copy().apply_translation([distance, 0, 0])},
        frame=frame,
        region=WRIST,
    )


def test_gap_limited_layers_fit_two_spheres_analytically():
    wrist = _two_spheres(10.3)  # 0.3 mm apart on the axis, widening away from it
    layers = cartilage_layers(wrist, CartilageSpec(minimum=0.2))
    lunate, capitate = sorted(layers, key=lambda l: l.bone != "lunate")
    base = np.asarray(lunate.base.vertices)
    # The gap from a point of the lunate's sphere to the capitate's: |p - (10.3, 0, 0)| - 5.
    gap = np.linalg.norm(base - [10.3, 0.0, 0.0], axis=1) - 5.0
    # The study's 0.7 mm where the joint space holds two layers, half of it (less the
    # clearance) where it does not: exact at every vertex up to the sphere's facets.
    expected = np.minimum(0.7, 0.5 * (gap - LAYER_CLEARANCE_MM))
    np.testing.assert_allclose(lunate.thickness, expected, atol=0.01)
    assert lunate.nominal == 0.7 and 0.3 < lunate.thinned_fraction < 1.0
    # Where half the gap less the clearance is under the 0.2 mm minimum (gap < 0.45 mm)
    # the bones all but touch: no cartilage there. That is a spherical cap of the lunate
    # about the axis, where |p - c| < 5.45: cos(theta) > (25 + 106.09 - 29.7025) / 103,
    # area 2 pi R^2 (1 - cos theta) = 2.46 mm^2.
    cos_theta = (25.0 + 10.3**2 - 5.45**2) / (2 * 5.0 * 10.3)
    assert lunate.trimmed_area == pytest.approx(2 * np.pi * 25.0 * (1.0 - cos_theta), rel=0.25)
    assert lunate.thickness.min() == pytest.approx(0.2, abs=0.01)
    # Neither reaches the other: no interpenetration for the FE model's contact pair.
    assert not intersects(Collider(lunate.mesh), Collider(capitate.mesh))
    assert overlap_fractions(layers, wrist.meshes()) == [0.0, 0.0]
    # With the study's fixed 0.7 mm the two layers cross wherever the gap is under 1.4 mm.
    fixed = cartilage_layers(wrist, FIXED)
    assert intersects(Collider(fixed[0].mesh), Collider(fixed[1].mesh))
    assert min(overlap_fractions(fixed, wrist.meshes())) > 0.2


def test_gap_limited_layers_of_the_shipped_wrist_never_meet(shipped_wrist):
    layers = cartilage_layers(shipped_wrist, CartilageSpec())
    by_joint: dict[str, list] = {}
    for layer in layers:
        by_joint.setdefault(layer.joint, []).append(layer)
        assert layer.mesh.is_watertight and layer.mesh.volume > 0
        to_manifold(layer.mesh, layer.joint)
        # Never thicker than the study's value; thinner only where the joint is narrow.
        assert layer.thickness.max() <= layer.nominal + 1e-9
    assert all(o == 0.0 for o in overlap_fractions(layers, shipped_wrist.meshes()))
    for joint, pair in by_joint.items():
        if len(pair) == 2:
            assert not intersects(Collider(pair[0].mesh), Collider(pair[1].mesh)), joint
    fitted = {l.joint for l in layers if l.thinned_fraction > 0.05}
    # The carpal joint spaces of the model are 0.2 to 1.3 mm at their narrowest: most are
    # thinned somewhere; the radiocarpal space (1.6 mm, the synthesised radius's) is not,
    # but for the clearance.
    assert {"lunate-capitate", "capitate-hamate", "capitate-mc3"} <= fitted
    radiolunate = [l for l in layers if l.joint == "radius-lunate"]
    assert all(l.mean_thickness > 0.75 for l in radiolunate)
    # Where mc3 and the capitate overlap (0.41 mm, the model's), the joint is left bare.
    [mc3] = [l for l in layers if l.joint == "capitate-mc3" and l.bone == "mc3"]
    assert mc3.trimmed_area > 10.0


def test_a_bad_cartilage_spec_is_refused():
    assert CartilageSpec().mode == "gap-limited"  # what the plans and the FE model use
    with pytest.raises(InputError, match="mode 'thick'"):
        CartilageSpec(mode="thick")
    with pytest.raises(InputError, match=r"unknown key\(s\) \['thickness'\]"):
        CartilageSpec.from_dict({"thickness": 1.0})


def _zigzag(vertices: np.ndarray, faces: np.ndarray) -> float:
    """How far the edge's vertices stray from the midpoints of their neighbours along it,
    per length of edge: about 0.5 for a sawtooth of whole triangles, 0 for a smooth line."""
    on, before, after = boundary_neighbours(faces)
    stray = np.linalg.norm(vertices[on] - 0.5 * (vertices[before] + vertices[after]), axis=1)
    return float(stray.sum() / np.linalg.norm(vertices[after] - vertices[on], axis=1).sum())


def test_a_layer_has_a_smooth_edge_on_its_bone_and_faces_the_other(shipped_wrist):
    for layer in cartilage_layers(shipped_wrist, CartilageSpec()):
        bone = shipped_wrist.bone(layer.bone).mesh
        joint = next(j for j in shipped_wrist.joints if j.name == layer.joint)
        patch = bone.faces[joint.surface(layer.bone).faces]
        used, local = np.unique(patch, return_inverse=True)
        raw = _zigzag(bone.vertices[used], local.reshape(-1, 3))
        smooth = _zigzag(np.asarray(layer.base.vertices), np.asarray(layer.base.faces))
        # The joint patch's edge follows the triangles (0.44 to 0.9 on the shipped wrist);
        # the layer's follows the smoothed outline.
        assert smooth < 0.25 and smooth < 0.4 * raw, layer.joint
        # Bonded: the base lies on the bone; the solid is the base and its top.
        assert closest_points(bone, layer.base.vertices).distance.max() < 1e-9
        np.testing.assert_allclose(np.linalg.norm(layer.directions, axis=1), 1.0)
        assert layer.mesh.is_watertight and layer.mesh.volume > 0
        n = len(layer.base.vertices)
        np.testing.assert_allclose(layer.mesh.vertices[n:], layer.top, atol=1e-12)
        # It grows from its bone toward the other one.
        toward = shipped_wrist.bone(layer.facing).landmarks.centroid - layer.base.centroid
        assert np.mean(layer.directions @ toward) > 0, layer.joint


def test_a_reamer_cuts_a_layer_along_its_surface(shipped_wrist):
    [layer] = [
        l
        for l in cartilage_layers(shipped_wrist, CartilageSpec())
        if l.joint == "radius-lunate" and l.bone == "lunate"
    ]
    # A ball reamer of 2 mm radius centred on the layer's middle: it reams a hole.
    base = np.asarray(layer.base.vertices)
    centre = base[np.argmin(np.linalg.norm(base - layer.base.centroid, axis=1))]

    def inside(points: np.ndarray) -> np.ndarray:
        return 2.0 - np.linalg.norm(points - centre, axis=1)

    cut = layer.cut_away(inside)
    assert cut.mesh.is_watertight and cut.volume < layer.volume
    # No prism enters the reamer: neither base nor top lies inside it...
    assert inside(np.asarray(cut.base.vertices)).max() <= 1e-9
    assert inside(cut.top).max() <= 1e-9
    # ...and the hole's edge follows the reamer's surface (where the base or the top meets
    # it): most of it within a tenth of the lunate's 0.6 mm edges, all within the snap
    # (the line moves through a vertex a quarter of an edge from it), where the old
    # face-by-face trim left whole triangles off it.
    on, _, _ = boundary_neighbours(np.asarray(cut.base.faces))
    hole = on[np.linalg.norm(np.asarray(cut.base.vertices)[on] - centre, axis=1) < 3.0]
    depth = np.maximum(inside(np.asarray(cut.base.vertices)[hole]), inside(cut.top[hole]))
    assert len(hole) >= 10 and np.median(depth) > -0.06
    assert np.all(depth > -SNAP * layer.base.edges_unique_length.max())
    # A tool that misses leaves the layer as it was; one that takes it all, nothing.
    assert layer.cut_away(lambda p: np.full(len(p), -1.0)) is layer
    assert layer.cut_away(lambda p: np.full(len(p), 1.0)) is None
