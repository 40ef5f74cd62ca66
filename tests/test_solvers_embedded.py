"""The embedded solver on small analytic cases: bars, neo-Hookean tension, spring chains,
friction, contact pressure, ties, connectors, and the errors of models that cannot stand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq

from vsurgery.errors import SolverError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.fe.meshes import box, faces_where
from vsurgery.fe.model import (
    Boundary,
    ContactPair,
    ElementBlock,
    FEModel,
    Interaction,
    Material,
    NodalLoad,
    NodeSet,
    Pressure,
    RigidConnectors,
    Section,
    SpringSet,
    Step,
    Surface,
    Tie,
)
from vsurgery.solvers.embedded.holding import brief, listing
from vsurgery.solvers.embedded.solver import _retry_cut, solve

TITANIUM = Material.linear_elastic("titanium", 110000.0, 0.33)


def _near(nodes: np.ndarray, point) -> int:
    return int(np.argmin(np.linalg.norm(nodes - np.asarray(point, float), axis=1)))


def _spread(nodes: np.ndarray, total) -> NodalLoad:
    """The force `total` (3,), N, shared equally by `nodes`."""
    return NodalLoad(
        "load", nodes, np.tile(np.asarray(total, float) / len(nodes), (len(nodes), 1))
    )


def _held_bar(
    element: str, E: float = 1000.0, nu: float = 0.3, stretch_mm: float = 0.01, nlgeom=False
):
    """A 4 x 1 x 1 mm bar on symmetry supports (x = 0, y = 0, z = 0 held normal to
    themselves), its end x = 4 moved by `stretch_mm` along x."""
    nodes, conn = box((4.0, 1.0, 1.0), (4, 1, 1), element)
    sets = [
        NodeSet(f"{axis}0", np.flatnonzero(np.isclose(nodes[:, i], 0)))
        for i, axis in enumerate("xyz")
    ]
    sets.append(NodeSet("end", np.flatnonzero(np.isclose(nodes[:, 0], 4.0))))
    material = Material.linear_elastic("m", E, nu)
    step = Step(
        nlgeom=nlgeom,
        boundaries=(
            Boundary("x0", (0,)),
            Boundary("y0", (1,)),
            Boundary("z0", (2,)),
            Boundary("end", (0,), stretch_mm),
        ),
        initial_increment=0.5 if nlgeom else 1.0,
    )
    return nodes, conn, sets, material, step


def _held_bar_model(element: str, material: Material | None = None, **bar) -> FEModel:
    """`_held_bar` (its keywords `bar`) as a model, of its own material or `material`."""
    nodes, conn, sets, own, step = _held_bar(element, **bar)
    material = material or own
    return FEModel(
        nodes=nodes,
        blocks=(ElementBlock("bar", element, conn),),
        materials=(material,),
        sections=(Section("bar", material.name),),
        node_sets=tuple(sets),
        steps=(step,),
    )


@pytest.mark.parametrize("element", ["C3D4", "C3D10", "C3D6", "C3D15", "C3D8", "C3D20"])
def test_a_bar_in_uniaxial_tension_gives_hookes_law_exactly(element):
    # sigma = E eps on every Gauss point, reaction = E eps A, lateral strain -nu eps.
    model = _held_bar_model(element)
    nodes = model.nodes
    solution = solve(model)
    eps = 0.01 / 4.0
    assert solution.stress[0][..., 0] == pytest.approx(1000.0 * eps, rel=1e-9)
    assert np.abs(solution.stress[0][..., 1:]).max() < 1e-9
    assert solution.reactions["end"][0] == pytest.approx(1000.0 * eps * 1.0, rel=1e-9)
    top = np.isclose(nodes[:, 1], 1.0)
    assert solution.displacement[top, 1] == pytest.approx(-0.3 * eps, rel=1e-9)
    assert np.allclose(solution.von_mises, 1000.0 * eps)


def _neo_hookean_uniaxial_force(stretch: float, C10: float, D1: float, area: float) -> float:
    """Axial force (N) on a compressible neo-Hookean bar (W = C10 (I1bar - 3) + (J-1)^2/D1)
    stretched by `stretch` with free lateral faces: solve sigma_yy(lateral stretch) = 0,
    then F = sigma_xx times the current area."""
    mu, K = 2 * C10, 2 / D1

    def sigma(lateral):
        J = stretch * lateral**2
        i1 = (stretch**2 + 2 * lateral**2) / 3
        common = K * (J - 1)
        return mu * J ** (-5 / 3) * (stretch**2 - i1) + common, mu * J ** (-5 / 3) * (
            lateral**2 - i1
        ) + common

    lateral = brentq(lambda lt: sigma(lt)[1], 0.5, 1.5)
    return sigma(lateral)[0] * lateral**2 * area


def test_a_neo_hookean_wedge_bar_stretched_by_30_percent_matches_the_analytic_force():
    cartilage = Material.neo_hookean("m", 0.28, 0.15)  # the study's Table 1 constants
    solution = solve(_held_bar_model("C3D15", cartilage, stretch_mm=1.2, nlgeom=True))
    expected = _neo_hookean_uniaxial_force(1.3, 0.28, 0.15, 1.0)
    assert solution.reactions["end"][0] == pytest.approx(expected, rel=2e-5)


@pytest.mark.parametrize("element", ["C3D10", "C3D20"])
def test_a_linear_elastic_bar_stretched_by_30_percent_under_nlgeom_is_saint_venant_kirchhoff(
    element,
):
    # Linear elasticity at finite strain is S = lambda tr(E) I + 2 mu E (as CalculiX takes
    # *ELASTIC in an NLGEOM step). Free laterally, uniaxially: S_yy = 0 gives E_yy = -nu
    # E_xx, so S_xx = E_young E_xx, and the force on the 1 mm^2 end is the first
    # Piola-Kirchhoff stress F_xx S_xx = 1.3 x 1000 x (1.3^2 - 1) / 2 = 448.5 N.
    solution = solve(_held_bar_model(element, stretch_mm=1.2, nlgeom=True))
    assert solution.reactions["end"][0] == pytest.approx(1.3 * 1000.0 * (1.3**2 - 1) / 2, rel=1e-6)


def _two_blocks_on_springs(law: str, force_x: float, nlgeom: bool = True):
    """Blocks a (x in [2, 3]) and b (x in [5, 6]), 1 mm titanium cubes, chained to four
    fixed ground nodes at x = 0: four springs ground-a (50 N/mm each), four a-b (20 N/mm),
    all of one law; `force_x` N pulls b along x."""
    na, ca = box((1.0, 1.0, 1.0), (1, 1, 1), "C3D10", origin=(2.0, 0.0, 0.0))
    nb, cb = box((1.0, 1.0, 1.0), (1, 1, 1), "C3D10", origin=(5.0, 0.0, 0.0))
    corners = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    nodes = np.vstack([na, nb, np.column_stack([np.zeros(4), corners])])
    cb = cb + len(na)
    ground = len(na) + len(nb) + np.arange(4)
    a_in = [_near(nodes, [2, *c]) for c in corners]
    a_out = [_near(nodes, [3, *c]) for c in corners]
    b_in = [_near(nodes, [5, *c]) for c in corners]
    make = {"tension": SpringSet.tension_only, "compression": SpringSet.compression_only}[law]
    b_nodes = np.unique(cb)
    model = FEModel(
        nodes=nodes,
        blocks=(
            ElementBlock("a", "C3D10", ca, part="a"),
            ElementBlock("b", "C3D10", cb, ids=100 + np.arange(len(cb)), part="b"),
        ),
        materials=(TITANIUM,),
        sections=(Section("a", "titanium"), Section("b", "titanium")),
        node_sets=(NodeSet("ground", ground),),
        springs=(
            make("ground-a", np.column_stack([ground, a_in]), 50.0),
            make("a-b", np.column_stack([a_out, b_in]), 20.0),
        ),
        steps=(
            Step(
                nlgeom=nlgeom,
                boundaries=(Boundary("ground"),),
                loads=(_spread(b_nodes, [force_x, 0, 0]),),
                initial_increment=0.25,
            ),
        ),
    )
    return model, np.unique(ca), b_nodes


def test_a_tension_only_spring_chain_holds_bodies_through_stabilisation_then_alone():
    # Springs in series: u_a = F / (4 k1), u_b = u_a + F / (4 k2); the titanium cubes
    # barely stretch. The bodies are held only by springs that are slack at the start.
    model, a, b = _two_blocks_on_springs("tension", 10.0)
    solution = solve(model)
    assert solution.spring_forces["ground-a"] == pytest.approx(2.5, rel=2e-3)
    assert solution.spring_forces["a-b"] == pytest.approx(2.5, rel=2e-3)
    assert solution.displacement[a, 0].mean() == pytest.approx(10 / 200, rel=5e-3)
    assert solution.displacement[b, 0].mean() == pytest.approx(10 / 200 + 10 / 80, rel=5e-3)
    # to a tenth of the solver's force tolerance (1e-4 of the load): Newton's corrections
    # are solved on the kept factorisation to a relative residual of 1e-3 (measured: 1e-8 N)
    assert solution.reactions["ground"] == pytest.approx([-10.0, 0, 0], abs=1e-4)
    share = solution.diagnostics["stabilisation_energy_share"]
    assert 0 < share < 0.05
    assert any("stabilisation: body(ies) a; b" in line for line in solution.log)
    assert solution.increments[-1].time == pytest.approx(1.0)


def test_compression_only_springs_push_and_carry_the_load():
    model, _, b = _two_blocks_on_springs("compression", -10.0)
    solution = solve(model)
    assert solution.spring_forces["a-b"] == pytest.approx(-2.5, rel=2e-3)
    assert solution.displacement[b, 0].mean() == pytest.approx(-(10 / 200 + 10 / 80), rel=5e-3)


def test_a_body_pushed_where_no_spring_resists_fails_naming_it_and_keeps_the_last_state():
    # step 1 pulls the chain (it holds); step 2 pushes, and nothing resists a push
    from dataclasses import replace

    model, _, b = _two_blocks_on_springs("tension", 10.0, nlgeom=False)
    pull = model.steps[0]
    push = replace(pull, name="push", loads=(_spread(b, [-10.0, 0, 0]),))
    with pytest.raises(
        SolverError, match=r"step 'push'.*did not converge.*a; b are held only"
    ) as error:
        solve(replace(model, steps=(pull, push)))
    last = error.value.last_converged
    converged = [i for i in last.increments if i.converged]
    assert [i.step for i in converged][:3] == ["step-1"] * 3  # step 1 was solved whole
    assert not last.increments[-1].converged  # and the failure is on record
    assert np.isfinite(last.displacement).all()


def test_a_body_that_nothing_holds_is_an_error_naming_it():
    model, _, _ = _two_blocks_on_springs("tension", 10.0)
    from dataclasses import replace

    loose = replace(model, springs=model.springs[:1])
    with pytest.raises(SolverError, match=r"part\(s\) b are free"):
        solve(loose)


def test_without_stabilisation_bodies_on_slack_springs_are_an_error():
    model, _, _ = _two_blocks_on_springs("tension", 10.0)
    with pytest.raises(SolverError, match="held only by contact or one-way springs"):
        solve(model, stabilisation=0.0)


def test_a_body_of_many_parts_is_named_briefly_in_messages():
    # a fused carpus is one body of some forty parts: its messages name the first few
    carpus = "+".join(["lunate", "triquetrum", "capitate"] + [f"layer-{k}" for k in range(37)])
    assert brief(carpus) == "lunate+triquetrum+capitate and 37 more parts"
    assert brief("a+b+c+d") == "a+b+c+d"  # "and 1 more part" would be no shorter
    assert listing(("a", carpus)) == "a; lunate+triquetrum+capitate and 37 more parts"


def _block_on_base(mu: float, tangential: float, element: str = "C3D10"):
    """A 2 x 2 x 1 mm block on a 4 x 4 x 1 mm base (fixed at its bottom), pressed by 1 MPa
    on its top, pulled along x by `tangential` N spread over its nodes, and tied to a fixed
    point by a 10 N/mm spring along x."""
    kind = ELEMENT_TYPES[element]
    nb, cb = box((4.0, 4.0, 1.0), (4, 4, 1), element)
    nt, ct = box((2.0, 2.0, 1.0), (3, 3, 1), element, origin=(1.0, 1.0, 1.0))
    nodes = np.vstack([nb, nt, [[-5.0, 2.0, 1.5]]])
    ct = ct + len(nb)
    top_nodes = np.unique(ct)
    base_top = faces_where(nodes, cb, kind, lambda p: np.isclose(p[:, 2], 1.0))
    block_bottom = faces_where(nodes, ct, kind, lambda p: np.isclose(p[:, 2], 1.0))
    block_top = faces_where(nodes, ct, kind, lambda p: np.isclose(p[:, 2], 2.0))
    base_bottom = np.flatnonzero(np.isclose(nodes[:, 2], 0.0) & (np.arange(len(nodes)) < len(nb)))
    soft = Material.linear_elastic("soft", 1000.0, 0.3)
    model = FEModel(
        nodes=nodes,
        blocks=(
            ElementBlock("base", element, cb, part="base"),
            ElementBlock("block", element, ct, ids=1000 + np.arange(len(ct)), part="block"),
        ),
        materials=(soft,),
        sections=(Section("base", "soft"), Section("block", "soft")),
        node_sets=(NodeSet("base-bottom", base_bottom), NodeSet("anchor", [len(nodes) - 1])),
        surfaces=(
            Surface("base-top", *base_top),
            Surface("block-bottom", block_bottom[0] + len(cb), block_bottom[1]),
            Surface("block-top", block_top[0] + len(cb), block_top[1]),
        ),
        springs=(
            SpringSet.linear("pull-back", [[len(nodes) - 1, _near(nodes, [1.0, 2.0, 1.5])]], 10.0),
        ),
        interactions=(
            Interaction("friction", stiffness=1000.0, friction=mu, stick_stiffness=1000.0),
        ),
        contacts=(
            ContactPair("block-on-base", "block-bottom", "base-top", "friction", adjust=0.01),
        ),
        steps=(
            Step(
                boundaries=(Boundary("base-bottom"), Boundary("anchor")),
                pressures=(Pressure("block-top", 1.0),),
                loads=(_spread(top_nodes, [tangential, 0, 0]),),
                initial_increment=0.25,
            ),
        ),
    )
    return model


@pytest.mark.parametrize("ratio", [0.5, 2.0])
def test_a_block_sticks_below_mu_n_and_slides_above(ratio):
    # Normal force N = 1 MPa x 4 mm^2. Below mu N, friction holds the block (it moves only
    # by the stick spring's elastic slip); above, friction is mu N and the pull-back spring
    # takes the rest: k x = T - mu N.
    mu, N = 0.3, 4.0
    T = ratio * mu * N
    solution = solve(_block_on_base(mu, T))
    contact = solution.contact["block-on-base"]
    assert contact.normal_force == pytest.approx(N, rel=1e-3)
    assert contact.force[2] == pytest.approx(N, rel=1e-3)
    assert contact.area == pytest.approx(4.0, rel=1e-6)
    spring = solution.spring_forces["pull-back"][0]
    if ratio < 1:
        assert -contact.force[0] == pytest.approx(T - spring, rel=1e-3)
        assert abs(spring) < 0.01 * T  # the block barely moves
    else:
        assert -contact.force[0] == pytest.approx(mu * N, rel=1e-3)
        assert spring == pytest.approx(T - mu * N, rel=1e-3)


def test_uniform_pressure_passes_through_contact_unchanged():
    # a block pressed on its base: contact force = p A (friction holds it sideways)
    solution = solve(_block_on_base(0.1, 0.0))
    contact = solution.contact["block-on-base"]
    assert contact.normal_force == pytest.approx(4.0, rel=1e-4)
    assert np.linalg.norm(contact.force[:2]) < 1e-3 * contact.normal_force
    assert solution.reactions["base-bottom"][2] == pytest.approx(4.0, rel=1e-4)


def _tied_blocks(divisions: tuple[int, int, int]) -> FEModel:
    """A 2 x 1 x 1 mm block (2 x 2 x 2 cells) tied at x = 2 to a second one meshed with
    `divisions` cells (its nodes are the slaves), stretched along x by 0.04 mm on symmetry
    supports."""
    n1, c1 = box((2.0, 1.0, 1.0), (2, 2, 2), "C3D10")
    n2, c2 = box((2.0, 1.0, 1.0), divisions, "C3D10", origin=(2.0, 0.0, 0.0))
    nodes = np.vstack([n1, n2])
    c2 = c2 + len(n1)
    kind = ELEMENT_TYPES["C3D10"]
    left_face = faces_where(nodes, c1, kind, lambda p: np.isclose(p[:, 0], 2.0))
    right_face = faces_where(nodes, c2, kind, lambda p: np.isclose(p[:, 0], 2.0))
    plane = {axis: np.flatnonzero(np.isclose(nodes[:, i], 0)) for i, axis in enumerate("xyz")}
    return FEModel(
        nodes=nodes,
        blocks=(
            ElementBlock("left", "C3D10", c1, part="left"),
            ElementBlock("right", "C3D10", c2, ids=500 + np.arange(len(c2)), part="right"),
        ),
        materials=(Material.linear_elastic("m", 1000.0, 0.3),),
        sections=(Section("left", "m"), Section("right", "m")),
        node_sets=(
            *(NodeSet(f"{a}0", v) for a, v in plane.items()),
            NodeSet("end", np.flatnonzero(np.isclose(nodes[:, 0], 4.0))),
        ),
        surfaces=(
            Surface("left-end", *left_face),
            Surface("right-start", right_face[0] + len(c1), right_face[1]),
        ),
        ties=(Tie("bond", "right-start", "left-end", tolerance=1e-6),),
        steps=(
            Step(
                boundaries=(
                    Boundary("x0", (0,)),
                    Boundary("y0", (1,)),
                    Boundary("z0", (2,)),
                    Boundary("end", (0,), 0.04),
                )
            ),
        ),
    )


def test_a_tie_to_a_nested_finer_mesh_passes_the_patch_test():
    # slave nodes at the master faces' nodes and mid-edges: the uniform field is exact,
    # sigma_xx = E eps = 1000 MPa x 0.01
    solution = solve(_tied_blocks((2, 4, 4)))
    for stress in solution.stress:
        assert stress[..., 0] == pytest.approx(10.0, rel=1e-9)
    assert any("tie 'bond'" in line and "bound exactly" in line for line in solution.log)


def test_a_tie_between_non_matching_meshes_carries_the_load():
    # A node-to-surface tie of non-matching meshes does not pass the patch test (the sides
    # distribute their nodal forces differently): the stress is right on average and
    # within 15% next to the interface; the force through the tie is right to 0.2%.
    solution = solve(_tied_blocks((3, 3, 3)))
    assert solution.reactions["end"][0] == pytest.approx(10.0, rel=2e-3)
    for stress in solution.stress:
        assert stress[..., 0].mean() == pytest.approx(10.0, rel=2e-3)
        assert stress[..., 0] == pytest.approx(10.0, rel=0.15)


def test_a_rigid_connector_carries_the_load_at_its_penalty_stiffness():
    # a titanium cube held by a rigid link at each of 4 corners to fixed points: the links
    # share the load, each stretched by its force over the penalty stiffness
    nodes, conn = box((1.0, 1.0, 1.0), (1, 1, 1), "C3D10", origin=(1.0, 0.0, 0.0))
    corners = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    ground = np.column_stack([np.zeros(4), corners])
    all_nodes = np.vstack([nodes, ground])
    ends = [_near(all_nodes, [1.0, *c]) for c in corners]
    g = len(nodes) + np.arange(4)
    cube_corners = [_near(nodes, [x, *c]) for x in (1.0, 2.0) for c in corners]
    model = FEModel(
        nodes=all_nodes,
        blocks=(ElementBlock("cube", "C3D10", conn),),
        materials=(TITANIUM,),
        sections=(Section("cube", "titanium"),),
        node_sets=(NodeSet("ground", g),),
        connectors=(RigidConnectors("links", np.column_stack([g, ends]), stiffness=1e3),),
        steps=(
            Step(
                nlgeom=True,
                boundaries=(Boundary("ground"),),
                loads=(_spread(cube_corners, [8.0, 0, 0]),),
            ),
        ),
    )
    solution = solve(model)
    links = solution.connector_forces["links"]
    assert links.sum() == pytest.approx(8.0, rel=1e-5)  # the links tilt a little (NLGEOM)
    assert links == pytest.approx(2.0, rel=0.02)  # the tet-split cube is not quite symmetric
    assert solution.reactions["ground"][0] == pytest.approx(-8.0, rel=1e-5)


def test_a_stiff_sphere_pressed_on_an_elastic_block_makes_hertz_contact():
    # Hertz (Johnson, Contact Mechanics, 1985, 4.2): a rigid sphere of radius R pressed by
    # F on a half-space of E* = E / (1 - nu^2) touches over a = (3 F R / (4 E*))^(1/3) with
    # peak pressure p0 = 3 F / (2 pi a^2). A quarter model, a paraboloid indenter 1000 times
    # stiffer, held only by the contact along z (so it is stabilised), meshed coarsely
    # (0.06 mm at the centre): the force is exact, the contact radius (from the area of the
    # Gauss points in contact) within 10%.
    R, E, nu, quarter = 10.0, 1000.0, 0.3, 10.0
    kind = ELEMENT_TYPES["C3D10"]

    def graded(nodes, size):  # cells shrink towards the axis x = y = 0
        nodes = nodes.copy()
        nodes[:, :2] = size * (nodes[:, :2] / size) ** 2
        return nodes

    nb, cb = box((4.0, 4.0, 4.0), (6, 6, 4), "C3D10", origin=(0.0, 0.0, -4.0))
    nb = graded(nb, 4.0)
    nb[:, 2] = -4.0 * (-nb[:, 2] / 4.0) ** 1.5
    ni, ci = box((2.0, 2.0, 1.0), (6, 6, 2), "C3D10")
    ni = graded(ni, 2.0)
    ni[:, 2] += (ni[:, 0] ** 2 + ni[:, 1] ** 2) / (2 * R) * (1 - ni[:, 2])
    nodes = np.vstack([nb, ni])
    ci = ci + len(nb)
    indenter = np.arange(len(nodes)) >= len(nb)
    flat = faces_where(nodes, cb, kind, lambda p: np.isclose(p[:, 2], 0.0))
    ball = faces_where(
        nodes,
        ci,
        kind,
        lambda p: indenter & np.isclose(p[:, 2], (p[:, 0] ** 2 + p[:, 1] ** 2) / (2 * R)),
    )
    top = np.flatnonzero(indenter & np.isclose(nodes[:, 2], 1.0))
    model = FEModel(
        nodes=nodes,
        blocks=(
            ElementBlock("block", "C3D10", cb, part="block"),
            ElementBlock("sphere", "C3D10", ci, ids=10000 + np.arange(len(ci)), part="sphere"),
        ),
        materials=(
            Material.linear_elastic("soft", E, nu),
            Material.linear_elastic("stiff", 1000 * E, nu),
        ),
        sections=(Section("block", "soft"), Section("sphere", "stiff")),
        node_sets=(
            NodeSet("x0", np.flatnonzero(np.isclose(nodes[:, 0], 0))),
            NodeSet("y0", np.flatnonzero(np.isclose(nodes[:, 1], 0))),
            NodeSet("base", np.flatnonzero(np.isclose(nodes[:, 2], -4.0))),
        ),
        surfaces=(Surface("flat", *flat), Surface("ball", ball[0] + len(cb), ball[1])),
        interactions=(Interaction("hard", 1e5),),
        contacts=(ContactPair("hertz", "flat", "ball", "hard"),),
        steps=(
            Step(
                boundaries=(Boundary("x0", (0,)), Boundary("y0", (1,)), Boundary("base")),
                loads=(_spread(top, [0, 0, -quarter]),),
                initial_increment=0.5,
            ),
        ),
    )
    solution = solve(model, linear_solver="amg-cg")
    F = 4 * quarter
    a = (3 * F * R / (4 * E / (1 - nu**2))) ** (1 / 3)
    contact = solution.contact["hertz"]
    assert 4 * contact.normal_force == pytest.approx(F, rel=5e-3)
    assert np.sqrt(4 * contact.area / np.pi) == pytest.approx(a, rel=0.1)
    # the peak of the penalty pressure at single Gauss points of this coarse mesh overshoots
    # Hertz's p0 (69 MPa against 45): only its order is checked
    p0 = 3 * F / (2 * np.pi * a**2)
    assert 0.9 * p0 < contact.peak_pressure < 2 * p0
    assert solution.diagnostics["stabilisation_energy_share"] < 0.05


def test_a_bar_crushed_beyond_its_length_names_the_element_that_turned_inside_out():
    model = _held_bar_model(
        "C3D15", Material.neo_hookean("m", 0.28, 0.15), stretch_mm=-4.4, nlgeom=True
    )
    [step] = model.steps
    model = dataclasses.replace(model, steps=(dataclasses.replace(step, minimum_increment=0.01),))
    with pytest.raises(SolverError, match=r"element \d+ of bar turned inside out"):
        solve(model)


def test_a_failed_settling_increment_is_solved_again_with_the_dampers_cut_by_less():
    assert _retry_cut(8.0) == pytest.approx(8.0**0.5)
    assert _retry_cut(4.0) == pytest.approx(2.0)  # the two rules meet
    # a failed increment that left the dampers as they were is not repeated as it was:
    # the dampers are made stiffer (the coarse healthy wrist's settling, 25 iterations)
    assert _retry_cut(1.0) == pytest.approx(0.5)
    cuts = [8.0]
    for _ in range(6):
        cuts.append(_retry_cut(cuts[-1]))
    assert np.all(np.diff(cuts) < 0)
