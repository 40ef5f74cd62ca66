"""A screw's beam reading from its solid stress field, against beam theory: a titanium
cylinder meshed by fTetWild, clamped at one end, pulled and bent at the other. fTetWild's
meshes differ from run to run: over four of them the readings were within 0.8% of N / A
and 0.6-2.8% of M r / I (the FE error of four quadratic tets across the section); asserted
within 4%."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.fe.elements import element_type
from vsurgery.fe.model import (
    Boundary,
    ElementBlock,
    FEModel,
    Material,
    NodalLoad,
    NodeSet,
    Section,
    Step,
)
from vsurgery.model.parts import quadratic
from vsurgery.model.tetmesh import tetrahedralize
from vsurgery.report.evaluation import HOT_SPOT_MM3, ZONE_SHARE, high_stress_zone, hot_spot
from vsurgery.report.sections import section_stress
from vsurgery.solvers.embedded.solver import solve

RADIUS, LENGTH = 1.2, 20.0  # mm: a 2.4 mm screw
PULL, SHEAR = 50.0, 10.0  # N at the free end, along the axis and across it


@pytest.fixture(scope="module")
def cantilever():
    surface = trimesh.creation.cylinder(radius=RADIUS, height=LENGTH, sections=48)
    surface.apply_translation((0.0, 0.0, LENGTH / 2))
    nodes, conn = quadratic(tetrahedralize(surface, edge=0.6, envelope=0.01))
    base = np.flatnonzero(np.isclose(nodes[:, 2], 0.0, atol=5e-3))
    tip = np.flatnonzero(np.isclose(nodes[:, 2], LENGTH, atol=5e-3))
    load = np.tile(np.array([SHEAR, 0.0, PULL]) / len(tip), (len(tip), 1))
    model = FEModel(
        nodes=nodes,
        blocks=(ElementBlock("screw", "C3D10", conn, region="plate", part="screw"),),
        materials=(Material.linear_elastic("ti", 110000.0, 0.33),),
        sections=(Section("screw", "ti"),),
        node_sets=(NodeSet("base", base), NodeSet("tip", tip)),
        steps=(
            Step(boundaries=(Boundary("base", (0, 1, 2)),), loads=(NodalLoad("pull", tip, load),)),
        ),
    )
    return model, solve(model)


@pytest.mark.parametrize("at", [6.0, 10.0, 14.0])
def test_the_section_reads_the_axial_and_bending_stress_of_beam_theory(cantilever, at):
    model, solution = cantilever
    nodes, conn = model.nodes, model.blocks[0].connectivity
    reading = section_stress(
        nodes,
        conn,
        element_type("C3D10"),
        solution.stress[0],
        origin=(0.0, 0.0, 0.0),
        axis=(0.0, 0.0, 1.0),
        at=at,
        radius=RADIUS,
        slab=0.45,
    )
    area, inertia = np.pi * RADIUS**2, np.pi * RADIUS**4 / 4
    moment = SHEAR * (LENGTH - at)  # N mm, about y
    assert reading["axial_MPa"] == pytest.approx(PULL / area, rel=0.04)
    # fTetWild's mesh differs from run to run: the bending reading, the FE error of four
    # quadratic tets across the section, was within 0.6-2.8% on four meshes and 4.8% on a
    # fifth (at 14 mm, where the moment is smallest)
    assert reading["bending_MPa"] == pytest.approx(moment * RADIUS / inertia, rel=0.06)
    assert reading["bending_moment_Nmm"] == pytest.approx(moment, rel=0.04)
    assert reading["axial_force_N"] == pytest.approx(PULL, rel=0.04)


def test_a_slab_beyond_the_solid_reads_nothing(cantilever):
    model, solution = cantilever
    nodes, conn = model.nodes, model.blocks[0].connectivity
    kind = element_type("C3D10")
    outside = section_stress(
        nodes, conn, kind, solution.stress[0], (0, 0, 0), (0, 0, 1), LENGTH + 5, RADIUS, 0.45
    )
    assert outside is None


def test_the_high_stress_zone_is_the_tension_side_at_the_clamp(cantilever):
    # von Mises is largest at the clamp on the tension side (bending plus the pull), and
    # falls linearly to the tip: above half the peak lies the part of the outer fibres
    # nearer the clamp.
    model, solution = cantilever
    nodes, conn = model.nodes, model.blocks[0].connectivity
    interface = np.zeros(len(nodes), dtype=bool)
    zone = high_stress_zone(model, solution, [0], np.ones(len(conn), dtype=bool), interface)
    peak = zone["threshold_MPa"] / ZONE_SHARE
    # the tension side (pushed along +x, the -x side stretches) holds more of it; the
    # zone may reach round to the compression side through the clamp
    assert zone["centre_mm"][0] < 0.0
    assert zone["centre_mm"][2] < LENGTH / 3
    assert ZONE_SHARE * peak < zone["mean_von_mises_MPa"] < peak
    assert not zone["at_screw_hole"]


def beam_hot_spot(volume: float) -> float:
    """Beam theory's mean axial stress over the most stressed `volume` mm^3 of the
    cantilever: sigma = N / A + M(z) x / I, integrated on a grid of the cylinder."""
    area, inertia = np.pi * RADIUS**2, np.pi * RADIUS**4 / 4
    x = np.linspace(-RADIUS, RADIUS, 121)
    z = np.linspace(0.0, LENGTH, 801)
    across, _ = np.meshgrid(x, x, indexing="ij")
    inside = np.add.outer(x**2, x**2) <= RADIUS**2
    stress = PULL / area + SHEAR * (LENGTH - z[:, None]) * across[inside][None, :] / inertia
    cell = (x[1] - x[0]) ** 2 * (z[1] - z[0])
    hottest = np.sort(np.abs(stress).ravel())[::-1][: round(volume / cell)]
    return float(hottest.mean())


def test_the_hot_spot_is_beam_theorys_most_stressed_volume(cantilever):
    # Measured on fTetWild meshes of 0.9, 0.6 and 0.4 mm: 123.2, 123.9, 124.9 MPa over
    # 1 mm^3 (the peak: 147, 145, 151 MPa), 4% under beam theory's 129.3 MPa, which
    # leaves out the clamp's restraint of the cross-section's Poisson contraction.
    model, solution = cantilever
    spot = hot_spot(model, solution, [0])
    assert spot["volume_mm3"] == HOT_SPOT_MM3 == 1.0
    assert spot["part"] == "screw"
    assert spot["implant_MPa"] == spot["by_part_MPa"]["screw"]
    assert spot["implant_MPa"] == pytest.approx(beam_hot_spot(HOT_SPOT_MM3), rel=0.06)
