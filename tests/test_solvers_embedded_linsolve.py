"""The embedded solver's linear solvers: choice by size, SuperLU on a nested-dissection
order, AMG-CG on a 1e5 stiffness contrast, and singular systems as errors."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from vsurgery.errors import SolverError
from vsurgery.fe.meshes import box
from vsurgery.solvers.embedded.assembly import SMALL_STRAIN, Law, SolidAssembler, SolidBlock
from vsurgery.solvers.embedded.linsolve import (
    LinearSolver,
    choose_method,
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
