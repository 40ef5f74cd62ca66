"""Element kernels and assembly of the embedded solver: patch test, rigid-body modes,
consistent tangents against finite differences, and the inverted-element error."""

from __future__ import annotations

import numpy as np
import pytest

from vsurgery.errors import ModelError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.fe.meshes import box
from vsurgery.solvers.embedded.assembly import (
    NEO_HOOKEAN,
    SAINT_VENANT_KIRCHHOFF,
    SMALL_STRAIN,
    Law,
    SolidAssembler,
    SolidBlock,
)

SOLIDS = ["C3D4", "C3D10", "C3D6", "C3D15", "C3D8", "C3D20"]
STEEL = {"E": 200000.0, "nu": 0.3}


def distorted_box(name: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A 2 x 1 x 1 mm box in 3 x 2 x 2 cells whose inner corner nodes are moved at random;
    mid-side nodes stay at the middle of their straight edges."""
    kind = ELEMENT_TYPES[name]
    nodes, conn = box((2.0, 1.0, 1.0), (3, 2, 2), name)
    inner = np.all((nodes > 1e-9) & (nodes < np.array([2.0, 1.0, 1.0]) - 1e-9), axis=1)
    nodes = (
        nodes + 0.06 * np.random.default_rng(seed).standard_normal(nodes.shape) * inner[:, None]
    )
    for k, (a, b) in enumerate(kind.edges if kind.order == 2 else ()):
        nodes[conn[:, kind.corners + k]] = 0.5 * (nodes[conn[:, a]] + nodes[conn[:, b]])
    return nodes, conn


def assembler(name: str, nodes, conn, law: Law) -> SolidAssembler:
    return SolidAssembler(nodes, [SolidBlock("box", name, conn, np.arange(1, len(conn) + 1), law)])


@pytest.mark.parametrize("name", SOLIDS)
def test_patch_test_a_linear_field_is_exact(name):
    # Patch test (Irons): on a distorted mesh a linear displacement field leaves no force
    # on inner nodes and gives the exact, uniform stress sigma = lambda tr(eps) I + 2 mu eps.
    nodes, conn = distorted_box(name)
    a = assembler(name, nodes, conn, Law(SMALL_STRAIN, STEEL))
    grad = np.array([[1.0, 0.2, -0.3], [0.1, -0.5, 0.4], [0.3, 0.2, 0.7]]) * 1e-3
    u = nodes @ grad.T + np.array([0.1, -0.2, 0.05])
    force = (a.matrix(a.linear_data()) @ u.ravel()).reshape(-1, 3)
    inner = np.all((nodes > 1e-6) & (nodes < np.array([2.0, 1.0, 1.0]) - 1e-6), axis=1)
    assert np.abs(force[inner]).max() < 1e-9 * np.abs(force).max()
    eps = 0.5 * (grad + grad.T)
    lam, mu = 115384.61538461539, 76923.07692307692  # E = 200 GPa, nu = 0.3
    exact = lam * np.trace(eps) * np.eye(3) + 2 * mu * eps
    assert np.allclose(a.stresses(u)[0], exact, atol=1e-8 * np.abs(exact).max())


@pytest.mark.parametrize("name", SOLIDS)
def test_a_free_mesh_has_exactly_six_zero_energy_modes(name):
    nodes, conn = box((2.0, 1.0, 1.0), (2, 1, 1), name)
    a = assembler(name, nodes, conn, Law(SMALL_STRAIN, STEEL))
    eigenvalues = np.linalg.eigvalsh(a.matrix(a.linear_data()).toarray())
    assert np.all(np.abs(eigenvalues[:6]) < 1e-8 * eigenvalues[-1])
    assert eigenvalues[6] > 1e-4 * eigenvalues[-1]  # no spurious (hourglass) mode


@pytest.mark.parametrize("name", ["C3D10", "C3D15", "C3D20"])
@pytest.mark.parametrize(
    "law",
    [
        Law(NEO_HOOKEAN, {"C10": 0.28, "D1": 0.15}),
        Law(SAINT_VENANT_KIRCHHOFF, {"E": 10.0, "nu": 0.3}),
    ],
    ids=["neo-hookean", "saint-venant-kirchhoff"],
)
def test_finite_strain_tangent_is_the_derivative_of_the_internal_force(name, law):
    nodes, conn = box((1.0, 1.0, 1.0), (1, 1, 1), name)
    a = assembler(name, nodes, conn, law)
    u = 0.08 * np.random.default_rng(1).standard_normal(nodes.shape)
    _, data, j_min = a.nonlinear(u)
    assert j_min > 0
    K = a.matrix(data).toarray()
    h = 1e-6
    numeric = np.empty_like(K)
    for i in range(K.shape[0]):
        step = np.zeros(u.size)
        step[i] = h
        plus, _, _ = a.nonlinear(u + step.reshape(-1, 3), tangent=False)
        minus, _, _ = a.nonlinear(u - step.reshape(-1, 3), tangent=False)
        numeric[:, i] = (plus - minus).ravel() / (2 * h)
    assert np.abs(K - numeric).max() < 1e-7 * np.abs(K).max()
    assert np.allclose(K, K.T, atol=1e-10 * np.abs(K).max())


def test_finite_strain_tangent_at_rest_is_the_small_strain_stiffness():
    nodes, conn = distorted_box("C3D10")
    linear = assembler("C3D10", nodes, conn, Law(SMALL_STRAIN, STEEL))
    svk = assembler("C3D10", nodes, conn, Law(SAINT_VENANT_KIRCHHOFF, STEEL))
    _, data, _ = svk.nonlinear(np.zeros_like(nodes))
    K, K0 = svk.matrix(data), linear.matrix(linear.linear_data())
    assert abs(K - K0).max() < 1e-10 * abs(K0).max()


@pytest.mark.parametrize(
    "law",
    [Law(NEO_HOOKEAN, {"C10": 0.28, "D1": 0.15}), Law(SAINT_VENANT_KIRCHHOFF, STEEL)],
    ids=["neo-hookean", "saint-venant-kirchhoff"],
)
def test_a_rigid_rotation_gives_no_finite_strain_stress(law):
    nodes, conn = box((1.0, 1.0, 1.0), (2, 2, 2), "C3D15")
    a = assembler("C3D15", nodes, conn, law)
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    force, _, j_min = a.nonlinear(nodes @ R.T - nodes, tangent=False)
    assert j_min == pytest.approx(1.0)
    # nothing but rounding: of forces of the size of the modulus times the 1 mm^2 faces
    modulus = law.constants.get("E", 2 * law.constants.get("C10", 0.0))
    assert np.abs(force).max() < 1e-12 * modulus


def test_an_inverted_element_is_an_error_naming_it():
    nodes, conn = box((1.0, 1.0, 1.0), (2, 1, 1), "C3D4")
    conn = conn.copy()
    conn[3, [1, 2]] = conn[3, [2, 1]]
    with pytest.raises(ModelError, match="element 4 of box is inverted"):
        assembler("C3D4", nodes, conn, Law(SMALL_STRAIN, STEEL)).linear_data()


def test_assembled_matrices_hold_their_blocks_in_c_order():
    # SciPy's and pyamg's BSR kernels take the block data flat: data not in C order is
    # copied whole at every product and smoothing sweep (it made a CG iteration at 1.5 M DOF
    # cost 10 s instead of 3 s).
    nodes, conn = box((2.0, 1.0, 1.0), (2, 1, 1), "C3D10")
    a = assembler("C3D10", nodes, conn, Law(SMALL_STRAIN, STEEL))
    assert a.linear_data().flags.c_contiguous
    svk = assembler("C3D10", nodes, conn, Law(SAINT_VENANT_KIRCHHOFF, STEEL))
    assert svk.nonlinear(np.full(nodes.shape, 0.01))[1].flags.c_contiguous
