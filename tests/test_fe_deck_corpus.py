"""Decks written the way other programs write them (tests/data/decks/, made by its
make_decks.py), each read and solved by both solvers: displacements and reactions agree
within 1%, and each answer meets its own reference (equilibrium, or the exact value)."""

import logging
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from vsurgery.errors import SolverError
from vsurgery.fe.deck import parse_deck, read_deck
from vsurgery.solvers import calculix
from vsurgery.solvers.calculix import results
from vsurgery.solvers.embedded.solver import solve

DECKS = Path(__file__).parent / "data" / "decks"
needs_ccx = pytest.mark.skipif(calculix.find_ccx() is None, reason="ccx is not installed")


#: deck -> what its reading warns of (keywords it skips, elements it reads as others)
CASES = {
    "calculix-cantilever-c3d20.inp": ["*DENSITY ignored"],
    "abaqus-block-c3d8.inp": ["*PREPRINT ignored", "*DENSITY ignored", "*RESTART ignored"],
    "freecad-plate-c3d10.inp": [],
    "prepomax-column-two-steps.inp": ["*DENSITY ignored", "*CONTROLS ignored"],
    "meshio-bracket-c3d10.inp": ["C3D10MH read as C3D10"],
    "calculix-springs.inp": [],
    "calculix-amplitudes.inp": [],
    "calculix-equations.inp": [],
    "calculix-punch-c3d8.inp": ["HARD contact is a linear penalty of 50000 MPa/mm"],
    "abaqus-equation-sets-c3d8.inp": [],
    "calculix-tie-node-surface-c3d8.inp": [],
    "calculix-adjust-node-set-c3d8.inp": [],
    "meshio-l-bracket-c3d10.inp": ["C3D10MH read as C3D10"],
    "calculix-punch-force-c3d8.inp": ["HARD contact is a linear penalty of 50000 MPa/mm"],
    "calculix-tabular-contact-c3d8.inp": [
        "the pressure stays 20 MPa beyond the table's last overclosure",
        "NODE TO SURFACE contact is solved face to face",
    ],
}

#: Where the solvers may differ by more than 1% of the largest displacement: at the
#: punch's contact nodes, ccx's face-to-face contact and the embedded solver's Gauss-point
#: one indent a coarse mesh differently (1.3% there; 0.4% in the root mean square, and the
#: force within 0.1%)
#: ... and at the tabular column's contact, where ccx's node-to-face springs press the
#: slave's nodes in by 0.0056 to 0.0060 mm and the embedded solver's Gauss points by
#: 0.00568 to 0.00573 mm (the exact state: uniform): 2.8% there, 0.4% elsewhere
DISPLACEMENT_TOLERANCE = {
    "calculix-punch-c3d8.inp": 0.02,
    "calculix-punch-force-c3d8.inp": 0.02,
    "calculix-tabular-contact-c3d8.inp": 0.03,
}


@pytest.fixture(scope="module")
def solved() -> dict:
    """Each deck's model and its embedded solution (ccx's when the test asks)."""
    return {name: (model := read_deck(DECKS / name), solve(model)) for name in CASES}


@pytest.mark.parametrize("name", CASES)
def test_reading_warns_of_what_it_skips(name, caplog):
    with caplog.at_level(logging.WARNING, logger="vsurgery.fe.deck.reader"):
        read_deck(DECKS / name)
    for expected in CASES[name]:
        assert any(expected in r.getMessage() for r in caplog.records), expected


def test_reactions_balance_the_loads(solved):
    # equilibrium: the supports carry the applied load (sums of the decks' loads)
    _, cantilever = solved["calculix-cantilever-c3d20.inp"]
    np.testing.assert_allclose(cantilever.reactions["FIX"], [0, 0, 20.0], atol=1e-6)
    _, block = solved["abaqus-block-c3d8.inp"]
    np.testing.assert_allclose(block.reactions["Base"], [0, 0, 5.0 * 10 * 10], atol=1e-6)
    _, plate = solved["freecad-plate-c3d10.inp"]
    np.testing.assert_allclose(plate.reactions["ConstraintFixed"], [-100.0, 0, 0], atol=1e-6)
    _, bracket = solved["meshio-bracket-c3d10.inp"]
    np.testing.assert_allclose(bracket.reactions["fixed"], [0, -30.0, 0], atol=1e-6)


def test_the_column_takes_both_steps(solved):
    # step 2 (OP=NEW): the base slides in x and y but at two nodes; the pressure is gone,
    # and 5 N in x on each of the 9 top nodes is held in x by the corner alone, its turn
    # about z (135 N mm) by the corner and the edge node 6 mm away in y
    model, column = solved["prepomax-column-two-steps.inp"]
    first, second = model.steps
    assert (first.initial_increment, first.maximum_increment) == (0.25, 0.5)
    assert sorted((b.nodes, b.axes) for b in second.boundaries) == [
        ("Base", (2,)), ("Corner", (0, 1)), ("Edge", (1,))
    ]  # fmt: skip
    assert second.pressures == () and first.pressures != ()
    # to a tenth of the solver's force tolerance (1e-4 of the load): the increments after
    # the first are solved on the kept factorisation to a relative residual of 1e-3 and
    # corrected once (measured: 8e-6 N)
    np.testing.assert_allclose(column.reactions["Corner"], [-45.0, -22.5, 0], atol=4.5e-4)
    np.testing.assert_allclose(column.reactions["Edge"], [0, 22.5, 0], atol=4.5e-4)
    np.testing.assert_allclose(column.reactions["Base"], [0, 0, 0], atol=4.5e-4)
    assert {i.step for i in column.increments} == {"step-1", "step-2"}


def test_springs_alone_give_the_exact_answer(solved):
    # springs in series: u4 = 10/100 + 10/200 + 10/400 mm (make_decks.calculix_springs)
    model, springs = solved["calculix-springs.inp"]
    assert model.blocks == ()
    np.testing.assert_allclose(springs.displacement[:, 0], [0, 0.1, 0.15, 0.175], atol=1e-9)


def test_the_cantilever_bends_as_a_beam(solved):
    # Timoshenko tip deflection P L^3 / (3 E I) + P L / (kappa G A), kappa = 10 (1 + nu) /
    # (12 + 11 nu) (Cowper 1966); the load is spread over the tip's nodes, not consistent,
    # and the clamp holds the warping: 3%
    model, cantilever = solved["calculix-cantilever-c3d20.inp"]
    P, L, E, nu, b = 20.0, 40.0, 210000.0, 0.3, 4.0
    inertia, G = b**4 / 12, E / (2 * (1 + nu))
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    exact = P * L**3 / (3 * E * inertia) + P * L / (kappa * G * b * b)
    tip = model.node_set("TIP")
    assert -cantilever.displacement[tip, 2].mean() == pytest.approx(exact, rel=0.03)


def ccx_on_the_deck_itself(name: str, model, folder: Path) -> np.ndarray:
    """(n, 3) mm, ccx's displacements on the deck as written (not as the model writes it)."""
    shutil.copy(DECKS / name, folder / "job.inp")
    subprocess.run([calculix.find_ccx(), "-i", "job"], cwd=folder, capture_output=True)
    tables = results.read_dat(folder / "job.dat")
    return results.node_table(tables, "displacements", model.node_ids)


@needs_ccx
def test_amplitudes_as_ccx_reads_them(solved, tmp_path):
    # the reference is ccx on the deck as written, its *AMPLITUDEs and all; the model
    # splits each step at the amplitudes' points instead
    model, embedded = solved["calculix-amplitudes.inp"]
    assert [s.name for s in model.steps] == ["step-1.1", "step-1.2", "step-2.1", "step-2.2"]
    ccx = ccx_on_the_deck_itself("calculix-amplitudes.inp", model, tmp_path)
    assert np.abs(ccx[:, 0]).max() == pytest.approx(0.01)  # the sway, fully applied
    assert np.abs(embedded.displacement - ccx).max() <= 0.01 * np.abs(ccx).max()
    top = model.node_set("TOP")
    np.testing.assert_allclose(embedded.reaction_forces[top, 2].sum(), 0.0, atol=1e-9)
    # the press ends at 0.5 of its 40 N and is held in step 2: the base carries it
    np.testing.assert_allclose(embedded.reactions["BASE"][2], 20.0, rtol=1e-9)


def test_equations_join_two_blocks_into_one_bar(solved, tmp_path):
    # uniform tension, exact in C3D8 (make_decks.calculix_equations): u_z(8) = 0.08 mm,
    # u_x(2) = u_y(2) = -0.006 mm, the joint's two nodes moving as one
    model, bar = solved["calculix-equations.inp"]
    assert len(model.equations) == 12
    top = model.node_set("TOP")
    np.testing.assert_allclose(bar.displacement[top, 2], 0.08, rtol=1e-9)
    np.testing.assert_allclose(bar.displacement[:, :2].min(), -0.006, rtol=1e-9)
    for eq in model.equations:
        moved = bar.displacement[eq.nodes, eq.axes]
        assert moved @ eq.coefficients == pytest.approx(0.0, abs=1e-12)
    if calculix.find_ccx() is not None:
        ccx = ccx_on_the_deck_itself("calculix-equations.inp", model, tmp_path)
        np.testing.assert_allclose(bar.displacement, ccx, atol=1e-9)


def test_equations_on_node_sets_are_one_per_node(solved):
    # make_decks.abaqus_equation_sets: 3 x 4 joint equations, the z ones on unsorted sets
    # given in reverse (matched as given), and 3 of the top's rest on its reference node;
    # the same exact uniform tension as calculix-equations.inp (ccx 2.20 refuses a set in
    # an *EQUATION term: the solvers compare on the model, written with node numbers)
    model, bar = solved["abaqus-equation-sets-c3d8.inp"]
    pairs = [model.node_ids[eq.nodes].tolist() for eq in model.equations]
    assert pairs[:4] == [[13, 3], [16, 6], [19, 9], [22, 12]]
    assert pairs[8:12] == [[22, 12], [19, 9], [16, 6], [13, 3]]
    assert pairs[12:] == [[18, 15], [21, 15], [24, 15]]
    top = model.node_set("TopRest")
    np.testing.assert_allclose(bar.displacement[top, 2], 0.08, rtol=1e-9)
    np.testing.assert_allclose(bar.displacement[:, :2].min(), -0.006, rtol=1e-9)
    np.testing.assert_allclose(bar.reactions["ZSym"], [0, 0, -40.0], atol=1e-9)


def test_a_tie_on_a_node_surface_as_ccx_reads_it(solved, tmp_path):
    # make_decks.calculix_tie_node_surface: the slave node surface is held as the faces of
    # its nodes (4 of the upper block's bottom); uniform tension, exact, and ccx on the
    # deck as written (its node surface and all)
    model, bars = solved["calculix-tie-node-surface-c3d8.inp"]
    (tie,) = model.ties
    assert len(model.surface(tie.slave)) == 4
    np.testing.assert_allclose(bars.displacement[:, 2].max(), 0.08, rtol=1e-9)
    np.testing.assert_allclose(bars.displacement[:, :2].min(), -0.006, rtol=1e-9)
    np.testing.assert_allclose(bars.reactions["ZSYM"], [0, 0, -40.0], atol=1e-9)
    if calculix.find_ccx() is not None:
        ccx = ccx_on_the_deck_itself("calculix-tie-node-surface-c3d8.inp", model, tmp_path)
        np.testing.assert_allclose(bars.displacement, ccx, atol=1e-8)


def test_a_punch_approaches_touches_and_presses_in(solved):
    # 0.02 mm of rigid approach in 0.1 s increments, then contact from one point: every
    # increment converges (the approach has no force to scale a tolerance by), and the
    # supports carry what the contact does
    _, punch = solved["calculix-punch-c3d8.inp"]
    assert len(punch.increments) == 10 and all(i.converged for i in punch.increments)
    (contact,) = punch.contact.values()
    assert contact.normal_force > 10.0
    np.testing.assert_allclose(-punch.reactions["PTOP"][2], contact.normal_force, rtol=1e-6)
    np.testing.assert_allclose(punch.reactions["BASE"][2], contact.normal_force, rtol=1e-6)


def test_adjust_by_a_node_set_moves_its_nodes_onto_the_master(solved, tmp_path):
    # make_decks.calculix_adjust_node_set: the column's bottom nodes, modelled 0.01 mm into
    # to 0.02 mm off the base, moved onto it by ADJUST=COLUMN_BOTTOM: uniform uniaxial
    # stress of 0.014 / (2/E + 4/E + 1/K) = 2 MPa, 8 N on 4 mm^2 (exact in small strain;
    # NLGEOM at 0.2% strain takes 0.3% off it). Unadjusted, ccx gives 6.0 N.
    model, column = solved["calculix-adjust-node-set-c3d8.inp"]
    assert column.reactions["FLOOR"][2] == pytest.approx(8.0, rel=0.005)
    assert column.contact["contact-185"].normal_force == pytest.approx(8.0, rel=0.005)
    top = model.node_set("TOP")
    strain = column.displacement[top, 0].max() / 2.0  # lateral, nu sigma / E
    assert strain == pytest.approx(0.3 * 2.0 / 1000.0, rel=0.01)
    if calculix.find_ccx() is not None:
        ccx = ccx_on_the_deck_itself("calculix-adjust-node-set-c3d8.inp", model, tmp_path)
        scale = np.abs(ccx).max()
        assert np.abs(column.displacement - ccx).max() <= 0.01 * scale


def test_adjust_by_a_distance_moves_every_overclosed_node(solved):
    # ADJUST=0.001 moves the bottom nodes off by up to 0.001 mm, and every overclosed one
    # however deep (the CalculiX manual, *CONTACT PAIR); the rest keep their gaps. Measured
    # with ccx 2.20 on this deck: 4.885 N (6.0 N without ADJUST, whose overclosures push;
    # adjusting only within 0.001 mm of either side would leave them). Gaps that differ
    # from node to node are where the two face-to-face formulations differ most: 1.2% here
    # (0.7% unadjusted, 0.02% adjusted flat)
    text = (DECKS / "calculix-adjust-node-set-c3d8.inp").read_text()
    model = parse_deck(text.replace("ADJUST=COLUMN_BOTTOM", "ADJUST=0.001"))
    column = solve(model)
    assert column.reactions["FLOOR"][2] == pytest.approx(4.885, rel=0.02)


def test_a_tabular_contact_law(solved, tmp_path):
    # make_decks.calculix_tabular_contact: 0.014 = 6 sigma / E + h(sigma), h on the table's
    # segment from 1 to 5 MPa: sigma = 0.0135 / 0.0065 MPa, on 4 mm^2 (exact in small strain;
    # NLGEOM at 0.2% strain takes 0.3% off). The table's own slopes would give 7.1 to 8.9 N
    exact = 4 * 0.0135 / 0.0065
    model, column = solved["calculix-tabular-contact-c3d8.inp"]
    assert column.reactions["FLOOR"][2] == pytest.approx(exact, rel=0.005)
    assert column.contact["contact-188"].normal_force == pytest.approx(exact, rel=0.005)
    if calculix.find_ccx() is not None:  # the deck as written: ccx's node-to-face contact
        ccx = ccx_on_the_deck_itself("calculix-tabular-contact-c3d8.inp", model, tmp_path)
        far = np.abs(model.nodes[:, 2] - 2.0) > 0.1  # off the contact
        scale = np.abs(ccx).max()
        assert np.abs(column.displacement - ccx)[far].max() <= 0.01 * scale


def test_a_real_size_deck_balances(solved):
    # meshio-l-bracket-c3d10.inp: 6180 nodes of fTetWild's tetrahedra, as meshio writes
    # them; the base carries the bolt's 200 N (its speed against ccx: docs/verification.md)
    model, bracket = solved["meshio-l-bracket-c3d10.inp"]
    assert model.n_nodes > 5000
    np.testing.assert_allclose(bracket.reactions["base"], [-200.0, 0, 0], atol=1e-6)


def test_a_punch_held_only_by_contact_under_a_force(solved, tmp_path):
    # make_decks.calculix_punch_force: 20 N on a punch 0.02 mm above the block, held by
    # nothing but the contact it has yet to make; the first correction (the stabilisation
    # alone holding it) once carried it through the block, out of the contact's reach.
    # Equilibrium: the block's base and the contact carry the 20 N
    model, punch = solved["calculix-punch-force-c3d8.inp"]
    assert all(i.converged for i in punch.increments)
    # to the solver's force tolerance, 2e-3 N: where within it the inexact Newton iterations
    # stop depends on their rounding (measured 1.3e-4 N, and 7.1e-4 N once the assembly
    # summed the same terms in another order)
    np.testing.assert_allclose(punch.reactions["BASE"], [0, 0, 20.0], atol=2e-3)
    assert punch.contact["contact-483"].normal_force == pytest.approx(20.0, rel=1e-4)
    top = model.node_set("PTOP")
    assert np.ptp(punch.displacement[top, 2]) < 1e-9  # the equations keep the top flat
    if calculix.find_ccx() is not None:  # the top's travel as ccx has it on the deck
        ccx = ccx_on_the_deck_itself("calculix-punch-force-c3d8.inp", model, tmp_path)
        assert punch.displacement[top, 2].mean() == pytest.approx(ccx[top, 2].mean(), rel=0.01)


def test_a_punch_free_to_tilt_under_a_force():
    # the force spread over the punch's top nodes, no equations: its top may tilt, held by
    # nothing but the contact; ccx 2.20 fails here (too many cutbacks, measured), so the
    # reference is equilibrium and the symmetry of the punch (no tilt)
    text = (DECKS / "calculix-punch-force-c3d8.inp").read_text()
    spread = text.split("*EQUATION")[0] + "*BOUNDARY" + text.split("*BOUNDARY", 1)[1]
    centre = spread.split("*CLOAD\n")[1].split(",")[0]
    spread = spread.replace(f"*CLOAD\n{centre}, 3, -20.", "*CLOAD\nPTOP, 3, -0.8")  # 25 nodes
    model = parse_deck(spread)
    assert model.equations == ()
    punch = solve(model)
    # to a tenth of the solver's force tolerance (measured: 1.3e-4 N)
    np.testing.assert_allclose(punch.reactions["BASE"], [0, 0, 20.0], atol=2e-4)
    assert punch.contact["contact-483"].normal_force == pytest.approx(20.0, rel=1e-4)
    top = model.node_set("PTOP")
    corners = top[np.argsort(model.nodes[top, 0] + 1e-3 * model.nodes[top, 1])[[0, -1]]]
    tilt = np.diff(punch.displacement[corners, 2])[0]
    assert abs(tilt) < 1e-3 * abs(punch.displacement[top, 2].mean())


@needs_ccx
@pytest.mark.parametrize("name", CASES)
def test_both_solvers_agree(name, solved):
    model, embedded = solved[name]
    ccx = calculix.solve(model)
    scale = np.abs(ccx.displacement).max()
    tolerance = DISPLACEMENT_TOLERANCE.get(name, 0.01)
    assert np.abs(embedded.displacement - ccx.displacement).max() <= tolerance * scale
    assert embedded.reactions.keys() == ccx.reactions.keys()
    # 1% of the largest reaction: a set that carries nothing carries ccx's round-off
    size = max(np.abs(r).max() for r in ccx.reactions.values())
    for set_name, reaction in ccx.reactions.items():
        np.testing.assert_allclose(embedded.reactions[set_name], reaction, atol=0.01 * size)


def test_the_verification_page_tables_the_corpus():
    # docs/verification.md is written by docs/verification/suite.py; its deck section must
    # be that of the decks as they are (rerun the suite after changing a deck)
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "verification"))
    import deck_corpus

    page = (Path(__file__).resolve().parents[1] / "docs" / "verification.md").read_text()
    assert deck_corpus.section() in page
    assert set(deck_corpus.CORPUS) == set(CASES)


def test_a_punch_on_dampers_settles_to_equilibrium():
    # the model's own stabilisation (Step.stabilisation): viscous dampers, 1e-2 of the
    # punch's stiffness, hold it all the way up its ramp, and at the full load the solver
    # weakens them increment by increment until they carry under 0.1% of the 20 N
    # (SETTLED); the contact then carries the rest, as in the test above
    import dataclasses

    from vsurgery.solvers.embedded.solver import SETTLED

    model = read_deck(DECKS / "calculix-punch-force-c3d8.inp")
    step = dataclasses.replace(model.steps[0], stabilisation=1e-2)
    punch = solve(dataclasses.replace(model, steps=(step,)))
    settling = [line for line in punch.log if "settling at the full load" in line]
    assert settling and "carrying" in settling[0]
    assert all(i.converged for i in punch.increments)
    assert punch.reactions["BASE"][2] == pytest.approx(20.0, rel=SETTLED)
    assert punch.contact["contact-483"].normal_force == pytest.approx(20.0, rel=SETTLED)


def test_a_punch_that_only_its_dampers_hold_sideways_stops_settling_named():
    # the punch of the test above, let free along x on its frictionless contact and pushed
    # 10 N that way: nothing but its dampers holds it there, so they carry that share of
    # the load increment after increment, and settling stops after SETTLING_PATIENCE of
    # them rather than after MAX_SETTLING, naming what the dampers still carry
    import dataclasses

    from vsurgery.fe.model import Boundary, NodalLoad
    from vsurgery.solvers.embedded.solver import MAX_SETTLING, SETTLING_PATIENCE, STALLED_SHARE

    model = read_deck(DECKS / "calculix-punch-force-c3d8.inp")
    [step] = model.steps
    held = tuple(
        Boundary(b.nodes, (1,)) if b.nodes.upper() == "PTOP" else b for b in step.boundaries
    )
    assert held != step.boundaries
    [control] = {int(n) for load in step.loads for n in load.nodes}
    sideways = NodalLoad("sideways", np.array([control]), np.array([[10.0, 0.0, 0.0]]))
    step = dataclasses.replace(
        step, stabilisation=1e-2, boundaries=held, loads=(*step.loads, sideways)
    )
    with pytest.raises(SolverError, match="settling stalled") as stopped:
        solve(dataclasses.replace(model, steps=(step,)))
    # nothing but the dampers carries the 10 N along x, a third of the 30 N applied (summed
    # in magnitude over the nodes); the punch also tips on its block, and they carry some
    # of the push down too
    carried = float(re.search(r"still carries ([\d.]+)% of the load", str(stopped.value))[1])
    assert 100 * STALLED_SHARE < 100 / 3 < carried < 100
    # converged at the full load: the ramp's last increment and SETTLING_PATIENCE settling
    # ones (some failed between them, solved again with the dampers cut by less)
    increments = stopped.value.last_converged.increments
    settled = [i for i in increments if i.converged and i.time >= step.time * (1 - 1e-9)]
    assert len(settled) == 1 + SETTLING_PATIENCE < MAX_SETTLING
