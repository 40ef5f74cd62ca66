"""The embedded solver's linear solvers: choice by size, SuperLU on a nested-dissection
order, AMG-CG on a 1e5 stiffness contrast, GMRES on a kept factorisation, and singular
systems as errors."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from vsurgery.errors import SolverError
from vsurgery.fe.meshes import box
from vsurgery.solvers.embedded import linsolve
from vsurgery.solvers.embedded.assembly import SMALL_STRAIN, Law, SolidAssembler, SolidBlock
from vsurgery.solvers.embedded.linsolve import (
    BUDGET,
    CONVERGED,
    LinearSolver,
    choose_method,
    gmres,
    nested_dissection,
    rigid_body_modes,
)


def test_small_systems_go_to_a_direct_solver_large_ones_to_amg_cg():
    assert choose_method(3_000, ["splu", "amg-cg"]) == "splu"
    assert choose_method(1_500_000, ["splu", "amg-cg"]) == "amg-cg"
    assert choose_method(300_000, ["pardiso", "splu", "amg-cg"]) == "pardiso"
    assert choose_method(600_000, ["pardiso", "cholmod", "splu", "amg-cg"]) == "amg-cg"


def test_rigid_body_modes_are_the_null_space_of_a_free_stiffness():
    nodes, conn = box((2.0, 1.0, 1.0), (2, 1, 1), "C3D10")
    block = SolidBlock(
        "b", "C3D10", conn, np.arange(len(conn)), Law(SMALL_STRAIN, {"E": 1e3, "nu": 0.3})
    )
    a = SolidAssembler(nodes, [block])
    K = a.matrix(a.linear_data())
    B = rigid_body_modes(nodes)
    assert np.abs(K @ B).max() < 1e-9 * abs(K).max()


def test_superlu_on_the_nested_dissection_order_solves_with_less_fill():
    # a 10 mm cube of 6 x 6 x 6 cells of C3D10 held at z = 0 (6 591 DOF)
    nodes, conn = box((10.0, 10.0, 10.0), (6, 6, 6), "C3D10")
    block = SolidBlock(
        "b", "C3D10", conn, np.arange(len(conn)), Law(SMALL_STRAIN, {"E": 1e3, "nu": 0.3})
    )
    a = SolidAssembler(nodes, [block])
    keep = (~np.repeat(np.isclose(nodes[:, 2], 0.0), 3)).astype(float)
    K = a.matrix(a.linear_data())
    A = (sp.diags(keep) @ K @ sp.diags(keep) + sp.diags(1.0 - keep)).tocsr()
    order = nested_dissection(A)
    # a permutation that keeps each node's three unknowns together
    assert sorted(order) == list(range(A.shape[0]))
    np.testing.assert_array_equal(order.reshape(-1, 3) % 3, np.tile([0, 1, 2], (len(nodes), 1)))

    def fill(M, spec):
        lu = spla.splu(M.tocsc(), permc_spec=spec, options={"SymmetricMode": True})
        return lu.L.nnz + lu.U.nnz

    # measured: 3.17 M entries of L + U, against 4.05 M by SuperLU's own minimum degree on
    # A + A^T and 8.33 M in the nodes' own order
    assert fill(A[order][:, order], "NATURAL") < 0.85 * fill(A, "MMD_AT_PLUS_A")
    b = A @ np.sin(np.arange(A.shape[0], dtype=float))
    x, record = LinearSolver(nodes, "splu").solve(A, b)
    np.testing.assert_allclose(x, spla.spsolve(A.tocsc(), b), rtol=1e-9, atol=1e-12)
    assert record.residual < 1e-12


def _layered_column(contrast: float):
    """A 6 x 6 x 13 mm column of titanium (E = 110 GPa) with a 1 mm layer `contrast` times
    softer in the middle (a cartilage layer between implant and bone), clamped at z = 0,
    loaded at z = 13: the stiffness matrix with its supports as unit rows, and the load."""
    nodes, conn = box((6.0, 6.0, 13.0), (3, 3, 13), "C3D10")
    z = nodes[conn].mean(axis=1)[:, 2]
    soft = (z > 6) & (z < 7)
    titanium = Law(SMALL_STRAIN, {"E": 110000.0, "nu": 0.3})
    layer = Law(SMALL_STRAIN, {"E": 110000.0 / contrast, "nu": 0.45})
    blocks = [
        SolidBlock("stiff", "C3D10", conn[~soft], np.arange((~soft).sum()), titanium),
        SolidBlock("soft", "C3D10", conn[soft], np.arange(soft.sum()), layer),
    ]  # fmt: skip
    a = SolidAssembler(nodes, blocks)
    K = a.matrix(a.linear_data())
    keep = (~np.repeat(np.isclose(nodes[:, 2], 0.0), 3)).astype(float)
    A = (sp.diags(keep) @ K @ sp.diags(keep) + sp.diags((1 - keep) * K.diagonal().mean())).tobsr(
        blocksize=(3, 3)
    )
    b = np.zeros(A.shape[0])
    top = np.flatnonzero(np.isclose(nodes[:, 2], 13.0))
    b[3 * top], b[3 * top + 2] = 1.0, -1.0
    return nodes, A, b


def test_amg_cg_converges_as_fast_with_a_1e5_stiffness_contrast_and_agrees_with_lu():
    nodes, A, b = _layered_column(1e5)
    _, A1, b1 = _layered_column(1.0)
    amg = LinearSolver(nodes, "amg-cg")
    x, record = amg.solve(A, b)
    _, uniform = LinearSolver(nodes, "amg-cg").solve(A1, b1)
    exact, _ = LinearSolver(nodes, "splu").solve(A, b)
    assert np.abs(x - exact).max() < 1e-6 * np.abs(exact).max()
    assert record.iterations <= 1.5 * uniform.iterations + 5  # contrast costs little
    # the hierarchy is reused: a second, similar solve needs no setup
    _, again = amg.solve(A, 1.1 * b)
    assert again.setup_seconds == 0.0 and again.iterations <= record.iterations + 5


def test_a_singular_system_is_a_solver_error():
    nodes, conn = box((1.0, 1.0, 1.0), (1, 1, 1), "C3D4")
    block = SolidBlock(
        "b", "C3D4", conn, np.arange(len(conn)), Law(SMALL_STRAIN, {"E": 1e3, "nu": 0.3})
    )
    a = SolidAssembler(nodes, [block])
    with pytest.raises(SolverError, match="singular"):
        LinearSolver(nodes, "splu").solve(a.matrix(a.linear_data()), np.ones(3 * len(nodes)))


def _unsymmetric_tangent(contrast: float, friction: float):
    """The layered column's stiffness (`_layered_column`) with an unsymmetric part of
    `friction` times its diagonal coupling each unknown to the next node's (a frictional
    contact tangent is unsymmetric in the same way): (nodes, A as CSR, b)."""
    nodes, A, b = _layered_column(contrast)
    coupling = sp.diags(friction * A.diagonal()[:-3], 3, shape=A.shape)
    return nodes, (A + coupling - coupling.T).tocsr(), b


def test_gmres_on_an_older_matrix_s_factors_meets_the_true_residual():
    # a Newton iteration's tangent and the next one's: the soft layer 30% stiffer, the
    # friction coupling doubled
    _, old, _ = _unsymmetric_tangent(1e5, 0.05)
    _, new, b = _unsymmetric_tangent(1e5 / 1.3, 0.1)
    lu = spla.splu(old.tocsc())
    M = spla.LinearOperator(old.shape, matvec=lu.solve, dtype=float)
    exact = spla.spsolve(new.tocsc(), b)
    x, iterations, status = gmres(new, b, M, None, 1e-8, 100, 100)
    assert status == CONVERGED and 1 < iterations < 100
    assert np.linalg.norm(b - new @ x) <= 1e-8 * np.linalg.norm(b)
    assert np.abs(x - exact).max() < 1e-5 * np.abs(exact).max()
    # restarted every 3 iterations it gets there too: each restart starts from the true
    # residual of the iterate reached
    x3, _, status3 = gmres(new, b, M, None, 1e-8, 300, 3)
    assert status3 == CONVERGED
    assert np.linalg.norm(b - new @ x3) <= 1e-8 * np.linalg.norm(b)
    # from a first guess as good as asked it takes no iteration
    assert gmres(new, b, M, exact, 1e-6, 100, 100)[1:] == (0, CONVERGED)
    # a budget too small is a budget reached, with the best iterate so far
    x2, iterations2, status2 = gmres(new, b, M, None, 1e-8, 2, 100)
    assert (iterations2, status2) == (2, BUDGET)
    assert np.linalg.norm(b - new @ x2) < np.linalg.norm(b)


def test_a_kept_factorisation_preconditions_the_next_unsymmetric_tangent():
    nodes, old, b_old = _unsymmetric_tangent(1e5, 0.05)
    _, new, b = _unsymmetric_tangent(1e5 / 1.3, 0.1)
    solver = LinearSolver(nodes, "splu")
    _, first = solver.solve(old, b_old, symmetric=False)
    assert first.setup_seconds > 0 and first.iterations == 0
    _, second = solver.solve(new, b, symmetric=False, rtol=1e-6)
    assert second.setup_seconds == 0.0 and second.iterations > 0
    assert second.residual <= 1e-6
    # a tangent far from the kept one gets its own factorisation
    _, far, b_far = _unsymmetric_tangent(1.0, 0.3)
    _, third = solver.solve(far, b_far, symmetric=False, rtol=1e-8)
    assert third.setup_seconds > 0 and third.residual < 1e-10


def test_a_kept_factorisation_that_needed_many_iterations_is_renewed_before_it_fails(
    monkeypatch,
):
    nodes, old, b_old = _unsymmetric_tangent(1e5, 0.05)
    _, new, b = _unsymmetric_tangent(1e5 / 1.3, 0.1)
    solver = LinearSolver(nodes, "splu")
    solver.solve(old, b_old, symmetric=False)
    _, reused = solver.solve(new, b, symmetric=False, rtol=1e-6)
    _, again = solver.solve(new, b, symmetric=False, rtol=1e-6)
    assert reused.setup_seconds == again.setup_seconds == 0.0
    # with the bar below what that reuse needed, the solve after it factorises
    monkeypatch.setattr(linsolve, "REFRESH_ITERATIONS", reused.iterations - 1)
    solver = LinearSolver(nodes, "splu")
    solver.solve(old, b_old, symmetric=False)
    assert solver.solve(new, b, symmetric=False, rtol=1e-6)[1].setup_seconds == 0.0
    _, renewed = solver.solve(new, b, symmetric=False, rtol=1e-6)
    assert renewed.setup_seconds > 0 and renewed.iterations == 0
