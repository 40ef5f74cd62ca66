"""The CalculiX back end: deck details ccx needs, a solve, its errors, a missing ccx."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from vsurgery.errors import SolverError
from vsurgery.fe.deck import read_deck, write_deck
from vsurgery.fe.meshes import box
from vsurgery.fe.model import Boundary, ElementBlock, FEModel, Material, NodeSet, Section, Step
from vsurgery.solvers import calculix

DATA = Path(__file__).parent / "data"
needs_ccx = pytest.mark.skipif(calculix.find_ccx() is None, reason="ccx is not installed")


def tet_cube() -> FEModel:
    nodes, conn = box((1, 1, 1), (1, 1, 1), "C3D10")
    nodes = nodes * 1.234567890123456  # numbers with every digit used
    base = np.flatnonzero(np.isclose(nodes[:, 2], 0))
    return FEModel(
        nodes=nodes,
        blocks=(ElementBlock("cube", "C3D10", conn),),
        materials=(Material.linear_elastic("bone", 18000.0, 0.2),),
        sections=(Section("cube", "bone"),),
        node_sets=(NodeSet("base", base),),
        steps=(Step(boundaries=(Boundary("base"),)),),
    )


def test_deck_uses_c3d10_and_fields_ccx_can_read():
    deck = write_deck(tet_cube())
    assert "TYPE=C3D10," in deck and "C3D10MH" not in deck
    node_lines = deck.split("*NODE, NSET=NALL\n")[1].split("*")[0].splitlines()
    fields = [f.strip() for line in node_lines for f in line.split(",")[1:]]
    assert max(len(f) for f in fields) <= 20  # ccx reads 20-character fields
    assert float(fields[-1]) == pytest.approx(1.234567890123456, rel=1e-12)


@needs_ccx
def test_a_deck_solved_by_ccx_with_its_files_kept(tmp_path):
    model = read_deck(DATA / "bar-c3d8.inp")
    solution = calculix.solve(model, work_dir=tmp_path)
    assert (tmp_path / "job.inp").exists() and (tmp_path / "job.frd").exists()
    assert solution.solver == "calculix" and solution.version == "2.20"
    # exact for a bar in tension: sigma = 10 MPa, u = sigma L / E, Poisson contraction
    np.testing.assert_allclose(solution.displacement[model.node_set("TIP"), 0], 0.1)
    np.testing.assert_allclose(solution.stress[0][..., 0], 10.0, rtol=1e-6)
    np.testing.assert_allclose(solution.reactions["LEFT"], [-10.0, 0, 0], atol=1e-6)
    # a set holding one axis reports only that axis
    np.testing.assert_allclose(solution.reactions["YZERO"], [0, 0, 0], atol=1e-6)
    assert solution.increments[-1].time == 1.0


@needs_ccx
def test_a_free_body_is_a_solver_error_naming_it():
    model = read_deck(DATA / "bar-c3d8.inp")
    step = dataclasses.replace(model.steps[0], boundaries=model.steps[0].boundaries[1:])
    with pytest.raises(SolverError, match=r"element block 'BAR'.*singular.*free to move"):
        calculix.solve(dataclasses.replace(model, steps=(step,)))


def test_missing_ccx_says_how_to_install(monkeypatch, tmp_path):
    monkeypatch.setenv(calculix.CCX_ENV, str(tmp_path / "no-ccx"))
    assert "apt-get install calculix-ccx" in calculix.unavailable()
    assert calculix.version() == "not installed"
    with pytest.raises(SolverError, match=r"not installed.*apt-get install calculix-ccx"):
        calculix.solve(tet_cube())


def tied_bars() -> FEModel:
    """A C3D8 bar tied end to end to a finer C3D10 bar (non-matching meshes), 2 x 1 x 1 mm,
    pulled by a 1 MPa pressure; a stiff rigid link spans the tie as a connector check."""
    from vsurgery.fe.meshes import block_surface, stack
    from vsurgery.fe.model import Pressure, RigidConnectors, Tie

    nodes, (lower, upper) = stack(
        [box((1, 1, 1), (2, 2, 2), "C3D8"), box((1, 1, 1), (3, 3, 3), "C3D10", origin=(1, 0, 0))]
    )
    blocks = (
        ElementBlock("lower", "C3D8", lower),
        ElementBlock("upper", "C3D10", upper, ids=np.arange(len(upper)) + 100),
    )

    def surface(name, block, x):
        return block_surface(name, nodes, blocks, block, lambda p: np.isclose(p[:, 0], x))

    in_lower = np.arange(len(nodes)) < upper.min()
    held = [
        NodeSet("x0", np.flatnonzero(np.isclose(nodes[:, 0], 0))),
        NodeSet("y0", np.flatnonzero(np.isclose(nodes[:, 1], 0))),
        NodeSet("z0", np.flatnonzero(np.isclose(nodes[:, 2], 0))),
    ]
    a = int(np.flatnonzero(in_lower & np.isclose(nodes, [0.5, 1, 1]).all(axis=1))[0])
    b = int(
        np.flatnonzero(
            ~in_lower
            & np.isclose(nodes[:, 0], 2)
            & np.isclose(nodes[:, 1], 1)
            & np.isclose(nodes[:, 2], 1)
        )[0]
    )
    return FEModel(
        nodes=nodes,
        blocks=blocks,
        materials=(Material.linear_elastic("m", 1000.0, 0.3),),
        sections=(Section("lower", "m"), Section("upper", "m")),
        node_sets=tuple(held),
        surfaces=(
            surface("lower-end", "lower", 1.0),
            surface("upper-start", "upper", 1.0),
            surface("upper-end", "upper", 2.0),
        ),
        ties=(Tie("glue", "upper-start", "lower-end", tolerance=0.01),),
        connectors=(RigidConnectors("link", [[a, b]], stiffness=1.0),),
        steps=(
            Step(
                boundaries=(Boundary("x0", (0,)), Boundary("y0", (1,)), Boundary("z0", (2,))),
                pressures=(Pressure("upper-end", -1.0),),
            ),
        ),
    )


@needs_ccx
def test_a_tie_between_unlike_meshes_carries_uniform_stress():
    model = tied_bars()
    solution = calculix.solve(model)
    # uniaxial 1 MPa through both bars. ccx's tie is not exact for this uniform field:
    # integration-point stresses stray by up to 3% (C3D8 side) and 8% (C3D10 side) next to
    # it, measured with ccx 2.20, so the check is on each bar's mean stress
    for stress in solution.stress:
        assert stress[..., 0].mean() == pytest.approx(1.0, rel=1e-2)
    tip = np.isclose(model.nodes[:, 0], 2.0)
    assert solution.displacement[tip, 0].mean() == pytest.approx(2.0 / 1000.0, rel=1e-2)
    # the link's force is its stiffness times its elongation (along x here), about 1.5 mm at
    # a strain of 1e-3, a little less because it pulls its own end back
    (a, b) = model.connectors[0].nodes[0]
    elongation = solution.displacement[b, 0] - solution.displacement[a, 0]
    np.testing.assert_allclose(solution.connector_forces["link"], [elongation], rtol=1e-4)
    assert elongation == pytest.approx(1.5e-3, rel=5e-2)


def gapped_blocks() -> FEModel:
    """A C3D10 block (1 mm cube, 2 x 2 x 2 cells) held at x = 0, and a wider one (1.2 mm
    across y, 3 x 3 x 3 cells) tied to it across a 0.3 mm gap, pulled at its far end by
    1 MPa and pushed across by 0.2 MPa: the wider block's rim nodes lie 0.1 mm beside the
    master face, 0.3 mm from it."""
    from vsurgery.fe.meshes import block_surface, stack
    from vsurgery.fe.model import Pressure, Tie

    nodes, (lower, upper) = stack(
        [
            box((1, 1, 1), (2, 2, 2), "C3D10"),
            box((1, 1.2, 1), (3, 3, 3), "C3D10", origin=(1.3, -0.1, 0)),
        ]
    )
    blocks = (
        ElementBlock("lower", "C3D10", lower),
        ElementBlock("upper", "C3D10", upper, ids=np.arange(len(upper)) + 1000),
    )

    def surface(name, block, axis, at):
        return block_surface(name, nodes, blocks, block, lambda p: np.isclose(p[:, axis], at))

    return FEModel(
        nodes=nodes,
        blocks=blocks,
        materials=(Material.linear_elastic("m", 1000.0, 0.3),),
        sections=(Section("lower", "m"), Section("upper", "m")),
        node_sets=(NodeSet("x0", np.flatnonzero(np.isclose(nodes[:, 0], 0))),),
        surfaces=(
            surface("lower-end", "lower", 0, 1.0),
            surface("upper-start", "upper", 0, 1.3),
            surface("upper-end", "upper", 0, 2.3),
            surface("upper-side", "upper", 1, -0.1),
        ),
        ties=(Tie("glue", "upper-start", "lower-end", tolerance=0.5),),
        steps=(
            Step(
                boundaries=(Boundary("x0"),),
                pressures=(Pressure("upper-end", -1.0), Pressure("upper-side", 0.2)),
            ),
        ),
    )


@needs_ccx
def test_ccx_binds_a_tie_as_the_embedded_solver_does():
    """ccx's own *TIE leaves untied the slave nodes whose projection misses the master
    face; vsurgery writes a tie as the equations the embedded solver binds it by, so the
    two solve one model: the same displacements to 1e-6 of the largest."""
    from vsurgery.solvers.calculix.solver import tied_by_equations
    from vsurgery.solvers.embedded.solver import solve

    model = gapped_blocks()
    deck = write_deck(tied_by_equations(model))
    assert "*TIE" not in deck and deck.count("*EQUATION") > 0
    ours = solve(model).displacement
    theirs = calculix.solve(model).displacement
    scale = np.abs(ours).max()
    assert scale > 1e-3
    np.testing.assert_allclose(theirs, ours, atol=1e-6 * scale)
