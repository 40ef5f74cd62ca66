"""Three bones held only by tension-only springs and cartilage contact, built as the wrist
will be, solved by the embedded solver and by CalculiX.

Three 4 x 4 x 3 mm bone blocks (C3D10, E = 18 000 MPa, nu = 0.2) are stacked along z; each
facing side carries a 0.5 mm cartilage layer of C3D15 wedges (neo-Hookean, C10 = 0.28 MPa,
D1 = 0.15 1/MPa, the study's Table 1) bonded to its bone by shared nodes. Facing layers start
0.05 mm apart. The bottom bone ("radius") is fixed. The middle bone ("lunate") is held only
by four slanted tension-only springs (50 N/mm) to each neighbour, like ligaments, and by
frictional contact (mu = 0.02, the study's radiocarpal value; gaps closed by an adjust
distance of 0.1 mm, which moves the slave nodes, or by a clearance of 0, which moves none).
The load comes through the top bone ("capitate"), whose upper face is driven 0.15 mm down
and 0.3 mm sideways, as the study drives its metacarpals: the cartilage is compressed, the
contacts slide, and the springs on one side go taut.
Measured with ccx 2.20: about 5.4 N through each joint, 0.54 N sideways at the radius, two
springs at about 0.74 N, the others slack.
"""

from __future__ import annotations

import numpy as np
import pytest

from vsurgery.errors import SolverError
from vsurgery.fe.meshes import block_surface, box, weld
from vsurgery.fe.model import (
    Boundary,
    ContactPair,
    ElementBlock,
    FEModel,
    Interaction,
    Material,
    NodeSet,
    Section,
    SpringSet,
    Step,
    Surface,
)
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry

BONE, LAYER, GAP = 3.0, 0.5, 0.05  # mm
PUSH, SHIFT = 0.15, 0.3  # mm, the capitate's prescribed motion down and along x


def bone_with_cartilage(name: str, z0: float, below: bool, above: bool):
    """Return the meshes (name, element, nodes, connectivity) of one bone and its layers."""
    parts = [
        (f"{name}-bone", "C3D10", *box((4, 4, BONE), (2, 2, 2), "C3D10", origin=(-2, -2, z0)))
    ]
    if below:
        parts.append(
            (
                f"{name}-cartilage-below",
                "C3D15",
                *box((4, 4, LAYER), (2, 2, 1), "C3D15", origin=(-2, -2, z0 - LAYER)),
            )
        )
    if above:
        parts.append(
            (
                f"{name}-cartilage-above",
                "C3D15",
                *box((4, 4, LAYER), (2, 2, 1), "C3D15", origin=(-2, -2, z0 + BONE)),
            )
        )
    return parts


#: How each pair's initial gap is closed: by moving its slave nodes, or by its clearance.
CLOSINGS = {"adjust": {"adjust": 0.1}, "clearance": {"clearance": 0.0}}


def build(closing: str = "adjust") -> FEModel:
    step = BONE + 2 * LAYER + GAP  # from one bone's base to the next
    bones = [
        bone_with_cartilage("radius", 0.0, below=False, above=True),
        bone_with_cartilage("lunate", step, below=True, above=True),
        bone_with_cartilage("capitate", 2 * step, below=True, above=False),
    ]
    # each bone is welded to its own layers only (the gaps keep the bones apart)
    node_chunks, blocks, offset, element_id = [], [], 0, 1
    for parts in bones:
        nodes, conns = weld([(n, c) for _, _, n, c in parts])
        for (name, element, _, _), conn in zip(parts, conns, strict=True):
            ids = np.arange(element_id, element_id + len(conn))
            bone_name = name.split("-")[0]
            region = "cortical" if name.endswith("bone") else "cartilage"
            blocks.append(
                ElementBlock(name, element, conn + offset, ids=ids, part=bone_name, region=region)
            )
            element_id += len(conn)
        node_chunks.append(nodes)
        offset += len(nodes)
    nodes = np.concatenate(node_chunks)

    def surface(block_name: str, z: float) -> Surface:
        return block_surface(
            block_name, nodes, blocks, block_name, lambda p: np.isclose(p[:, 2], z)
        )

    tops = [BONE + LAYER, step + BONE + LAYER]  # upper cartilage faces of radius and lunate
    surfaces = (
        surface("radius-cartilage-above", tops[0]),
        surface("lunate-cartilage-below", tops[0] + GAP),
        surface("lunate-cartilage-above", tops[1]),
        surface("capitate-cartilage-below", tops[1] + GAP),
    )

    def near(point) -> int:
        return int(np.argmin(np.linalg.norm(nodes - np.asarray(point), axis=1)))

    springs = []
    # On each side face a ligament runs slantwise from one bone to the next, the opposite
    # face's the other way round, so that some of them stretch whichever way a bone slides.
    for lower, upper, z_low, z_up in (
        ("radius", "lunate", 2.25, step + 0.75),
        ("lunate", "capitate", step + 2.25, 2 * step + 0.75),
    ):
        ends = []
        for side in (-2, 2):
            ends.append([near((side, -side / 2, z_low)), near((side, side / 2, z_up))])
            ends.append([near((side / 2, side, z_low)), near((-side / 2, side, z_up))])
        springs.append(SpringSet.tension_only(f"{lower}-{upper}", ends, 50.0))
    base = np.flatnonzero(np.isclose(nodes[:, 2], 0.0))
    top = np.flatnonzero(np.isclose(nodes[:, 2], 2 * step + BONE))
    return FEModel(
        nodes=nodes,
        blocks=tuple(blocks),
        materials=(
            Material.linear_elastic("cortical", 18000.0, 0.2),
            Material.neo_hookean("cartilage", 0.28, 0.15),
        ),
        sections=tuple(
            Section(b.name, "cortical" if b.region == "cortical" else "cartilage") for b in blocks
        ),
        node_sets=(NodeSet("radius-base", base), NodeSet("capitate-top", top)),
        surfaces=surfaces,
        springs=tuple(springs),
        interactions=(Interaction("cartilage-contact", stiffness=100.0, friction=0.02),),
        contacts=(
            ContactPair(
                "radiolunate",
                "lunate-cartilage-below",
                "radius-cartilage-above",
                "cartilage-contact",
                **CLOSINGS[closing],
            ),
            ContactPair(
                "lunocapitate",
                "capitate-cartilage-below",
                "lunate-cartilage-above",
                "cartilage-contact",
                **CLOSINGS[closing],
            ),
        ),
        steps=(
            Step(
                nlgeom=True,
                initial_increment=0.25,
                maximum_increment=0.5,
                boundaries=(
                    Boundary("radius-base"),
                    Boundary("capitate-top", (0,), SHIFT),
                    Boundary("capitate-top", (1,)),
                    Boundary("capitate-top", (2,), -PUSH),
                ),
            ),
        ),
    )


REGISTRY = Registry(get_plugin_manager(autoload=False))
_solutions: dict = {}


def solved(name: str, closing: str):
    """Solve the stack once per solver and closing (a failure, too, is kept and raised
    again)."""
    solver = REGISTRY.solver(name)
    if solver.available() is not None:
        pytest.skip(solver.available())
    key = (name, closing)
    if key not in _solutions:
        try:
            _solutions[key] = solver.solve(build(closing))
        except SolverError as exc:
            _solutions[key] = exc
    if isinstance(_solutions[key], SolverError):
        raise _solutions[key]
    return _solutions[key]


def pull_on(model: FEModel, solution, name: str, end: int) -> np.ndarray:
    """The total force (3,) N that spring set `name` exerts on its ends number `end`."""
    (pairs,) = [s.nodes for s in model.springs if s.name == name]
    x = model.nodes + solution.displacement
    towards = x[pairs[:, 1 - end]] - x[pairs[:, end]]
    unit = towards / np.linalg.norm(towards, axis=1)[:, None]
    return (solution.spring_forces[name][:, None] * unit).sum(axis=0)


@pytest.mark.parametrize("closing", CLOSINGS)
@pytest.mark.parametrize("name", ["embedded", "calculix"])
def test_each_solver_balances_the_stack(name, closing):
    solution = solved(name, closing)
    radius, capitate = solution.reactions["radius-base"], solution.reactions["capitate-top"]
    np.testing.assert_allclose(radius, -capitate, atol=1e-3 * np.linalg.norm(radius))
    assert radius[2] > 1.0 and radius[0] < -0.1  # compressed, and dragged along -x
    # the lunate is held by the two contacts and the springs alone: they must balance
    model = build()
    below, above = solution.contact["radiolunate"].force, solution.contact["lunocapitate"].force
    springs = pull_on(model, solution, "radius-lunate", 1)
    springs = springs + pull_on(model, solution, "lunate-capitate", 0)
    assert np.linalg.norm(below - above + springs) <= 0.02 * np.linalg.norm(below)
    for pair in ("radiolunate", "lunocapitate"):  # both joints slide: shear = mu N
        contact = solution.contact[pair]
        assert contact.shear_force == pytest.approx(0.02 * contact.normal_force, rel=0.1)
    for springs in solution.spring_forces.values():  # tension-only: some taut, none pushing
        assert springs.min() >= 0 and springs.max() > 0.1


@pytest.mark.parametrize("closing", CLOSINGS)
def test_embedded_and_calculix_agree_within_2_percent(closing):
    embedded, ccx = solved("embedded", closing), solved("calculix", closing)
    for boundary in ("radius-base", "capitate-top"):
        a, b = embedded.reactions[boundary], ccx.reactions[boundary]
        assert np.linalg.norm(a - b) <= 0.02 * np.linalg.norm(b), (boundary, a, b)
    for pair in ("radiolunate", "lunocapitate"):
        a, b = embedded.contact[pair], ccx.contact[pair]
        assert a.normal_force == pytest.approx(b.normal_force, rel=0.02), pair
    share = embedded.diagnostics.get("stabilisation_energy_share")
    assert share is not None and share < 0.05, share  # reported, and under the bound
