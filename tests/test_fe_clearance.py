"""A contact pair's clearance (``*CLEARANCE``): surfaces that start touching wherever they
face each other, without moving a node, read and written as CalculiX does and solved
alike by both solvers on flat faces. On curved non-matching faces CalculiX 2.20 closes
the gap only at the slave nodes, and takes an overlap as load; the embedded solver
closes it at every contact point, as the geometry that touches does."""

import re
from pathlib import Path

import numpy as np
import pytest

from vsurgery.errors import ModelError
from vsurgery.fe.deck import parse_deck, write_deck
from vsurgery.fe.meshes import block_surface, box, stack
from vsurgery.fe.model import (
    Boundary,
    ContactPair,
    ElementBlock,
    FEModel,
    Interaction,
    Material,
    NodeSet,
    Pressure,
    Section,
    Step,
    Surface,
)
from vsurgery.solvers import calculix
from vsurgery.solvers.embedded.solver import solve

DECKS = Path(__file__).parent / "data" / "decks"
PAIR = "SPUNCH, SBLOCK\n"


def punch(extra: str) -> str:
    """The corpus's rounded punch (its bottom 0.02 mm above the block at its lowest and
    curving away) with `extra` after its contact pair."""
    text = (DECKS / "calculix-punch-c3d8.inp").read_text()
    assert PAIR in text
    return text.replace(PAIR, PAIR + extra)


CLOSED = "*CLEARANCE, MASTER=SBLOCK, SLAVE=SPUNCH, VALUE=0.0\n"


@pytest.fixture(scope="module")
def closed():
    model = parse_deck(punch(CLOSED), "punch-closed.inp")
    return model, solve(model)


def test_the_clearance_is_read_and_written():
    model = parse_deck(punch(CLOSED))
    (pair,) = model.contacts
    assert pair.clearance == 0.0 and pair.adjust == 0.0
    assert CLOSED.strip() in write_deck(model)
    (open_pair,) = parse_deck(punch("")).contacts
    assert open_pair.clearance is None
    assert "*CLEARANCE" not in write_deck(parse_deck(punch("")))


@pytest.mark.parametrize(
    ("card", "message"),
    [
        ("*CLEARANCE, MASTER=SBLOCK, SLAVE=SPUNCH, TABULAR\n1, 0.0\n", "TABULAR"),
        ("*CLEARANCE, MASTER=SBLOCK, SLAVE=SPUNCH\n", "VALUE= missing"),
        ("*CLEARANCE, MASTER=SBLOCK, SLAVE=SPUNCH, VALUE=tight\n", "a distance in mm"),
        ("*CLEARANCE, MASTER=SPUNCH, SLAVE=SBLOCK, VALUE=0\n", "no *CONTACT PAIR"),
    ],
)
def test_a_clearance_that_cannot_be_read_is_refused_at_its_line(card, message):
    text = punch(card)
    line = text[: text.index("*CLEARANCE")].count("\n") + 1
    with pytest.raises(ModelError, match=re.escape(message)) as caught:
        parse_deck(text, "punch.inp")
    assert f"punch.inp:{line}:" in str(caught.value)


def test_a_closed_punch_carries_from_its_whole_face(closed):
    # The open punch first touches at its lowest point and carries 18.2 N at the end
    # (ccx 18.20 N); closed, its whole face presses from the first increment and carries
    # over five times that, without a node moved
    _, solution = closed
    assert all(i.converged for i in solution.increments)
    (contact,) = solution.contact.values()
    # within the solver's force tolerance (1e-4 of the largest nodal force)
    np.testing.assert_allclose(-solution.reactions["PTOP"][2], contact.normal_force, rtol=1e-4)
    assert contact.normal_force > 5 * 18.2


@pytest.mark.skipif(calculix.find_ccx() is None, reason="ccx is not installed")
def test_both_solvers_agree_on_a_closed_punch(closed):
    # measured: embedded 99.31 N, ccx 99.35 N; displacements within 0.7% of the largest
    model, embedded = closed
    ccx = calculix.solve(model)
    np.testing.assert_allclose(embedded.reactions["PTOP"], ccx.reactions["PTOP"], atol=0.5)
    scale = np.abs(ccx.displacement).max()
    assert np.abs(embedded.displacement - ccx.displacement).max() <= 0.01 * scale


def bowl(
    overlap: float, clearance: float | None = 0.0, pressure: float = 1e-6, radius: float = 5.0
) -> FEModel:
    """Two C3D10 shells of a cylinder (`radius` mm to the lower's top, 4 mm square, 1 mm
    thick, non-matching meshes of 2 and 3 cells a side), the upper one's bottom `overlap`
    mm inside the lower's top (negative: that far apart), in frictionless contact with it
    at `clearance` (None: the geometric gap); the lower held at its base, the upper's top
    held across and pressed by `pressure` MPa."""
    side, t = 4.0, 1.0
    flat, (lower, upper) = stack(
        [
            box((side, side, t), (2, 2, 1), "C3D10"),
            box((side, side, t), (3, 3, 1), "C3D10", origin=(0, 0, t)),
        ]
    )
    x, y, z = flat.T
    r = radius - z  # the cylinder's axis at height `radius` above the base's middle
    r[upper.min() :] += overlap
    angle = (x - side / 2) / radius
    nodes = np.column_stack([r * np.sin(angle), y, radius - r * np.cos(angle)])
    blocks = (
        ElementBlock("lower", "C3D10", lower),
        ElementBlock("upper", "C3D10", upper, ids=np.arange(len(upper)) + 1000),
    )

    def surface(name: str, block: str, height: float) -> Surface:
        return block_surface(name, flat, blocks, block, lambda p: np.isclose(p[:, 2], height))

    return FEModel(
        nodes=nodes,
        blocks=blocks,
        materials=(Material.linear_elastic("gel", 10.0, 0.3),),
        sections=(Section("lower", "gel"), Section("upper", "gel")),
        node_sets=(
            NodeSet("base", np.flatnonzero(np.isclose(z, 0.0))),
            NodeSet("top", np.flatnonzero(np.isclose(z, 2 * t))),
        ),
        surfaces=(
            surface("lower-top", "lower", t),
            surface("upper-bottom", "upper", t),
            surface("upper-top", "upper", 2 * t),
        ),
        interactions=(Interaction("seat-behaviour", 50.0, 0.0),),
        contacts=(
            ContactPair(
                "seat", "upper-bottom", "lower-top", "seat-behaviour", clearance=clearance
            ),
        ),
        steps=(
            Step(
                nlgeom=True,
                boundaries=(Boundary("base"), Boundary("top", (0, 1))),
                pressures=(Pressure("upper-top", pressure),),
            ),
        ),
    )


def sinks(model: FEModel, solver) -> float:
    """How far the upper shell's top moves toward the lower one, mm (the mean over it)."""
    return -float(solver(model).displacement[model.node_set("top"), 2].mean())


@pytest.mark.skipif(calculix.find_ccx() is None, reason="ccx is not installed")
def test_on_curved_shells_ccx_closes_a_clearance_only_at_the_slave_nodes():
    """Measured with ccx 2.20, 0.1 MPa on the upper shell. Touching (no clearance), both
    solvers agree: 0.01493 and 0.01492 mm. Set 0.05 mm apart and closed by a clearance of
    0, the embedded solver gives 0.01495 mm (it closes the gap at every Gauss point); ccx
    0.02647 mm, 77 % more, with half the area in contact (6.8 of 12.8 mm^2): ccx moves
    each slave node onto the master by a clearance of its own (its source computes the
    clearance node by node), so that between the nodes of non-matching curved faces the
    gaps it leaves are of the size of the faces' sagitta. The wrist's cartilage tops (5 mm
    faces on curved joints) are closed so, and there ccx's joints carry on 2 to 4 times
    smaller areas at 5 to 15 times the peak pressure (docs/calculix-crosscheck.md, fourth
    run)."""
    touching = [sinks(bowl(0.0, None, 0.1), s) for s in (solve, calculix.solve)]
    np.testing.assert_allclose(touching[0], touching[1], rtol=5e-3)
    closed = bowl(-0.05, 0.0, 0.1)
    assert sinks(closed, solve) == pytest.approx(touching[1], rel=0.01)
    assert sinks(closed, calculix.solve) > 1.5 * touching[1]


@pytest.mark.skipif(calculix.find_ccx() is None, reason="ccx is not installed")
def test_ccx_takes_an_overlap_at_a_clearance_of_0_as_load():
    """Measured with ccx 2.20: a curved shell set 0.1 mm into another at a clearance of 0
    is pushed out by 0.0997 mm, as if the overlap were load (with C3D8, C3D15 and C3D20
    alike; ``ADJUST`` does the same), where the embedded solver starts it touching,
    unloaded, and it stays. Started 0.1 mm apart, both keep it within 1 % of the gap of
    where it is (ccx moves it 0.9 um, the embedded solver 0.3 nm). So ccx presses a plate
    seated in a coarse bone onto it at rest, and the wrist's cross-check compares what the
    load adds to ccx's state at rest (`vsurgery.report.crosscheck.from_rest`). Should a
    later ccx honour the clearance, this fails, and that comparison is no longer needed."""
    overlapping = bowl(0.1)
    assert abs(sinks(overlapping, solve)) < 1e-5
    assert -sinks(overlapping, calculix.solve) > 0.9 * 0.1
    apart = bowl(-0.1)
    assert abs(sinks(apart, solve)) < 1e-4
    assert abs(sinks(apart, calculix.solve)) < 0.01 * 0.1
