"""Compute stress and tangent moduli of the solid materials at integration points.

The neo-Hookean law takes the deformation gradient F (m, 3, 3) and returns the Kirchhoff
stress tau = J sigma (m, 3, 3), MPa, and the spatial moduli c (m, 3, 3, 3, 3), MPa, of the
Lie derivative of tau, so that the tangent stiffness of a total-Lagrangian element is
``int_V0 (g c g + g tau g I) dV0`` with g the spatial shape-function gradients.

- `neo_hookean`: W = C10 (I1bar - 3) + (J - 1)^2 / D1, the compressible form of Abaqus and
  CalculiX (``*HYPERELASTIC, NEO HOOKE``): mu = 2 C10, bulk modulus K = 2 / D1.

`lame(E, nu)` converts Young's modulus and Poisson's ratio to (lambda, mu).
"""

from __future__ import annotations

import numpy as np

_I = np.eye(3)
#: The symmetric fourth-order identity: (d_ik d_jl + d_il d_jk) / 2.
_I4 = 0.5 * (np.einsum("ik,jl->ijkl", _I, _I) + np.einsum("il,jk->ijkl", _I, _I))
_II = np.einsum("ij,kl->ijkl", _I, _I)


def lame(E: np.ndarray | float, nu: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Return the Lame constants (lambda, mu), MPa, of Young's modulus `E`, MPa, and
    Poisson's ratio `nu`."""
    E, nu = np.asarray(E, dtype=float), np.asarray(nu, dtype=float)
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def neo_hookean(F: np.ndarray, C10: np.ndarray, D1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (tau, c) of the compressible neo-Hookean solid at deformation gradients `F`.

    `C10` (MPa) and `D1` (1/MPa) are scalars or (m,) arrays. The deviatoric moduli follow
    Simo and Hughes (Computational Inelasticity, 1998, ch. 9) for W = mu/2 (I1bar - 3).
    """
    mu = 2.0 * np.asarray(C10, dtype=float)[..., None, None]
    K = 2.0 / np.asarray(D1, dtype=float)[..., None, None]
    J = np.linalg.det(F)[:, None, None]
    b_bar = J ** (-2.0 / 3.0) * F @ F.transpose(0, 2, 1)
    tr = np.trace(b_bar, axis1=1, axis2=2)[:, None, None]
    s = mu * (b_bar - tr / 3 * _I)  # deviatoric Kirchhoff stress
    p = K * (J - 1)
    tau = s + J * p * _I
    mu_bar = (mu * tr / 3)[..., None, None]
    c = (
        2 * mu_bar * (_I4 - _II / 3)
        - 2 / 3 * (np.einsum("mij,kl->mijkl", s, _I) + np.einsum("ij,mkl->mijkl", _I, s))
        + (J * (p + J * K))[..., None, None] * _II
        - (2 * J * p)[..., None, None] * _I4
    )
    return tau, c
