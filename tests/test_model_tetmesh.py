"""Tetrahedral meshing: fTetWild on nested spheres, bisection to a maximum edge, the
cancellous core, quadratic parts and their quality."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.fe.model import ElementBlock
from vsurgery.geometry.collision import signed_distance
from vsurgery.model.cortex import cancellous_core
from vsurgery.model.parts import Refinement, Sizing, mesh_bone, quadratic
from vsurgery.model.quality import block_quality, min_dihedral_deg
from vsurgery.model.tetmesh import TetMesh, boundary_faces, refine, tetrahedralize


def sphere(radius: float, subdivisions: int = 4) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)


@pytest.fixture(scope="module")
def nested() -> TetMesh:
    """A 10 mm sphere with a 6 mm one inside, meshed at 2 mm."""
    return tetrahedralize(sphere(10.0), [sphere(6.0)], edge=2.0, envelope=0.05)


def test_nested_regions_have_the_volumes_of_their_spheres(nested):
    volumes = nested.volumes
    assert (volumes > 0).all()
    outer, inner = sphere(10.0).volume, sphere(6.0).volume
    # fTetWild keeps the surfaces within its 0.05 mm envelope: well within 1% here.
    assert volumes.sum() == pytest.approx(outer, rel=0.01)
    assert volumes[nested.region == 1].sum() == pytest.approx(inner, rel=0.02)


def test_regions_share_nodes_on_the_inner_surface(nested):
    # The faces between the two regions lie on the 6 mm sphere.
    faces = np.sort(nested.tets[:, [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]], axis=2)
    inner = {tuple(f) for f in faces[nested.region == 1].reshape(-1, 3)}
    outer = {tuple(f) for f in faces[nested.region == 0].reshape(-1, 3)}
    shared = np.array(sorted(inner & outer))
    radii = np.linalg.norm(nested.nodes[shared], axis=2)
    assert len(shared) > 100
    assert np.abs(radii - 6.0).max() < 0.1


def test_refinement_bounds_every_edge_and_keeps_the_mesh_conforming(nested):
    refined = refine(nested, 1.8)
    assert refined.edge_lengths().max() <= 1.8
    assert nested.edge_lengths().max() > 1.8  # there was something to do
    # Bisection only splits elements: the volume of each region is exactly kept.
    assert refined.volumes.sum() == pytest.approx(nested.volumes.sum(), rel=1e-12)
    for region in (0, 1):
        assert refined.volumes[refined.region == region].sum() == pytest.approx(
            nested.volumes[nested.region == region].sum(), rel=1e-12
        )
    # Conforming: every face is shared by two tetrahedra or lies on the boundary, and the
    # boundary is the same closed surface (its area unchanged).
    before = _boundary_area(nested)
    assert _boundary_area(refined) == pytest.approx(before, rel=1e-12)
    assert (refined.volumes > 0).all()
    assert min_dihedral_deg(refined.nodes, refined.tets).min() > 3.0


def _boundary_area(mesh: TetMesh) -> float:
    elements, faces = boundary_faces(mesh.tets)
    pattern = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]])[faces]
    surface = trimesh.Trimesh(mesh.nodes, np.take_along_axis(mesh.tets[elements], pattern, axis=1))
    assert surface.is_watertight and surface.volume > 0  # outward and closed
    return float(surface.area)


def test_quadratic_tets_put_a_node_at_the_middle_of_each_edge(nested):
    nodes, elements = quadratic(nested)
    assert elements.shape == (len(nested.tets), 10)
    middle = nodes[elements[:, 4]]  # the C3D10's 5th node lies on edge 1-2
    assert np.allclose(middle, 0.5 * (nodes[elements[:, 0]] + nodes[elements[:, 1]]))
    block = ElementBlock("ball", "C3D10", elements)
    quality = block_quality(nodes, block)
    assert quality["invalid"] == 0
    # Straight-sided quadratic tets have a constant Jacobian: the scaled one is 1.
    assert quality["min_scaled_jacobian"] == pytest.approx(1.0)


def test_the_core_of_a_sphere_is_the_sphere_2_6_mm_smaller():
    core = cancellous_core(sphere(10.0), 2.6)
    radii = np.linalg.norm(core.vertices, axis=1)
    assert core.is_watertight
    # Within a tenth of the grid pitch (0.3 mm), and the faceting of the 10 mm sphere.
    assert np.abs(radii - 7.4).max() < 0.05


def test_a_bone_thinner_than_twice_the_cortex_has_no_core():
    slab = trimesh.creation.box(extents=[20.0, 20.0, 4.0])
    assert cancellous_core(slab, 2.6) is None


def test_a_drilled_bone_keeps_its_cortex_where_it_was(tmp_path, monkeypatch):
    monkeypatch.setenv("VSURGERY_CACHE_DIR", str(tmp_path))
    bone = sphere(8.0, 3)
    drill = trimesh.creation.cylinder(radius=1.2, height=30.0, sections=24)
    from vsurgery.geometry.boolean import difference

    drilled = difference(bone, [drill])
    part = mesh_bone("lunate", drilled, bone, max_edge=2.5, envelope=0.15, cortex=2.6)
    assert part.regions == ("cortical", "cancellous")
    nodes = part.nodes[: len(part.linear.nodes)]
    tets = part.linear.tets
    volumes = part.linear.volumes
    # A 0.15 mm envelope on an 8 mm ball (area 800 mm^2) allows about 2% of its volume.
    assert volumes.sum() == pytest.approx(drilled.volume, rel=0.02)
    # The cancellous core is the 5.4 mm sphere less the hole: no cortex grew around the
    # drill hole (cortical elements next to the hole, inside the core's radius, are few).
    centres = nodes[tets].mean(axis=1)
    core = part.region == 1
    radius = np.linalg.norm(centres, axis=1)
    assert radius[core].max() < 5.4 + 0.3
    assert volumes[core].sum() == pytest.approx(
        4 / 3 * np.pi * 5.4**3 - np.pi * 1.2**2 * 2 * 5.4 * 0.97, rel=0.05
    )
    # Meshed once: the second call reads the cache.
    again = mesh_bone("lunate", drilled, bone, max_edge=2.5, envelope=0.15, cortex=2.6)
    assert np.array_equal(again.elements, part.elements)
    assert signed_distance(drilled, nodes).min() > -0.1


def test_the_bone_around_a_screw_is_meshed_at_the_finer_size():
    # A 30 mm cube meshed at 5 mm, with a 2.4 mm screw's axis across it: no edge within
    # 3 mm of the axis is longer than 1.8 mm, none elsewhere longer than 5 mm, and the
    # cube's volume is kept (fTetWild is asked for the fine size there, and the edges it
    # leaves longer are bisected).
    cube = trimesh.creation.box(extents=[30.0, 30.0, 30.0])
    axis = np.array([[[-8.0, 0.0, 0.0], [8.0, 0.0, 0.0]]])
    sizing = Sizing((Refinement(1.8, 3.0, segments=axis),), 5.0)
    plain = refine(tetrahedralize(cube, edge=5.0, envelope=0.4), 5.0)
    fine = refine(tetrahedralize(cube, edge=5.0, envelope=0.4, sizing=sizing), sizing.limit)
    for mesh in (plain, fine):
        assert mesh.volumes.sum() == pytest.approx(27000.0, rel=0.005)  # corners rounded
        assert (mesh.volumes > 0).all()
    edges, _ = fine.edges()
    ends = fine.nodes[edges]
    length = np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1)
    near = sizing.near(ends.mean(axis=1))
    assert near.sum() > 100
    assert length[near].max() <= 1.8 + 1e-9
    assert length.max() <= 5.0 + 1e-9
    # most of the refinement is near the axis: the cube away from it is as coarse as before
    assert np.median(length[~near]) > 2.5
    assert len(fine.tets) > len(plain.tets)


def test_the_bone_under_an_articular_patch_is_meshed_at_the_finer_size():
    # A 30 mm cube at 5 mm with a 6 mm x 6 mm patch of points on its top face (a joint's
    # articular surface, 0.5 mm apart) refined to 1.2 mm within 1.5 mm of it: the top face
    # under the patch has 1.2 mm edges, so a 36 mm^2 patch is covered by tens of boundary
    # faces where the plain mesh gives it about one; a second zone (a screw's, 1.8 mm)
    # elsewhere keeps its own size: each point gets the finest of the zones it lies in.
    cube = trimesh.creation.box(extents=[30.0, 30.0, 30.0])
    u = np.arange(-3.0, 3.01, 0.5)
    patch = np.array([(x, y, 15.0) for x in u for y in u])
    axis = np.array([[[-8.0, 0.0, -8.0], [8.0, 0.0, -8.0]]])
    sizing = Sizing((Refinement(1.2, 1.5, points=patch), Refinement(1.8, 3.0, segments=axis)), 5.0)
    assert sizing.limit(np.array([[0.0, 0.0, 15.0], [0.0, 0.0, -8.0], [0.0, 0.0, 0.0]])) == (
        pytest.approx([1.2, 1.8, 5.0])
    )
    fine = refine(tetrahedralize(cube, edge=5.0, envelope=0.4, sizing=sizing), sizing.limit)
    assert fine.volumes.sum() == pytest.approx(27000.0, rel=0.005)
    edges, _ = fine.edges()
    ends = fine.nodes[edges]
    length = np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1)
    middle = ends.mean(axis=1)
    on_patch = (np.abs(middle[:, :2]).max(axis=1) < 3.0) & (middle[:, 2] > 14.5)
    assert on_patch.sum() > 20
    assert length[on_patch].max() <= 1.2 + 1e-9
    assert length.max() <= 5.0 + 1e-9
    assert np.median(length[~sizing.near(middle)]) > 2.5
