"""Assemble the solid elements' stiffness and internal forces, vectorised and in chunks.

The global stiffness is a block sparse (BSR, 3 x 3 blocks) matrix over nodes. Its pattern
is built once from every element's node pairs; each element's 3 x 3 node-pair blocks know
their slot in the matrix's data array, so an assembly (the linear elements' constant
stiffness once, the nonlinear elements' tangent at every Newton iteration) is a batched
element kernel followed by one scatter-add into that array. Elements are processed in
chunks so that the element matrices never all sit in memory at once.

Linear-elastic elements under small strain use the isotropic closed form
``K_aibj = int lambda dNa_i dNb_j + mu dNa_j dNb_i + mu d_ij dNa_k dNb_k``; finite-strain
elements use the total-Lagrangian tangent: neo-Hookean ones with spatial gradients and
moduli (`constitutive`), linear-elastic ones under NLGEOM (Saint Venant-Kirchhoff, as
CalculiX takes ``*ELASTIC`` in an NLGEOM step: S = lambda tr(E) I + 2 mu E) in the
reference configuration, which needs a quarter of the products.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from vsurgery.errors import ModelError
from vsurgery.fe.materials import LINEAR_ELASTIC, NEO_HOOKEAN
from vsurgery.solvers.embedded import constitutive
from vsurgery.solvers.embedded.shape import SHAPES, Shape

#: Bytes of element arrays one chunk may hold (about 6 arrays of this size are alive).
CHUNK_BYTES = 64 * 2**20

#: The laws: the core's two material models, and linear elasticity at finite strain.
SMALL_STRAIN = LINEAR_ELASTIC
SAINT_VENANT_KIRCHHOFF = "saint-venant-kirchhoff"


@dataclass(frozen=True)
class Law:
    """A material law and its constants: `kind` is `SMALL_STRAIN` or
    `SAINT_VENANT_KIRCHHOFF` (constants ``E``, MPa, and ``nu``) or `NEO_HOOKEAN` (``C10``,
    MPa, and ``D1``, 1/MPa)."""

    kind: str
    constants: dict[str, float]

    @property
    def is_linear(self) -> bool:
        """Whether the element's stiffness is constant (small strain, linear elastic)."""
        return self.kind == SMALL_STRAIN


@dataclass(frozen=True)
class SolidBlock:
    """Elements of one type and material: `connectivity` (ne, n_nodes) indexes the node
    array (CalculiX node order); `element_ids` (ne,) are the user's numbers, for messages;
    `name` is the part or region, for messages and per-part outputs."""

    name: str
    element_type: str
    connectivity: np.ndarray = field(repr=False)
    element_ids: np.ndarray = field(repr=False)
    law: Law

    @property
    def shape(self) -> Shape:
        """The element's shape functions and Gauss rule."""
        return SHAPES[self.element_type]


def reference_gradients(
    shape: Shape, coordinates: np.ndarray, block: SolidBlock | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return dN/dX (ne, nq, nn, 3), 1/mm, and the Gauss weight times det J (ne, nq), mm^3,
    of elements with node `coordinates` (ne, nn, 3), mm.

    An element with det J <= 0 at a Gauss point (inverted or degenerate) is a `ModelError`
    naming it (`block` gives the names).
    """
    dN = shape.gradients(shape.points)  # (nq, nn, 3)
    # a few matrix products per Gauss point beat one einsum over all of them
    Xt = coordinates.transpose(0, 2, 1)
    J = np.stack([Xt @ dN[q] for q in range(len(dN))], axis=1)  # (ne, nq, 3, 3)
    det = np.linalg.det(J)
    if not np.all(det > 0):
        bad = int(np.argwhere(~(det > 0))[0, 0])
        where = f"element {block.element_ids[bad]} of {block.name}" if block else f"element {bad}"
        raise ModelError(
            f"{where} is inverted or degenerate (Jacobian determinant {det[bad].min():.3g} "
            "mm^3 at a Gauss point): check its node order and coordinates"
        )
    inverse = np.linalg.inv(J)
    G = np.stack([dN[q] @ inverse[:, q] for q in range(len(dN))], axis=1)
    return G, det * shape.weights


def _chunks(n: int, per_element_bytes: int) -> list[slice]:
    size = max(1, CHUNK_BYTES // max(per_element_bytes, 1))
    return [slice(i, min(i + size, n)) for i in range(0, n, size)]


def small_strain_stiffness(G: np.ndarray, w: np.ndarray, lam: float, mu: float) -> np.ndarray:
    """Return the element stiffness blocks (nc, nn, nn, 3, 3), N/mm, of isotropic
    linear-elastic elements with gradients `G` (nc, nq, nn, 3) and weights `w` (nc, nq)."""
    nc, nq, nn, _ = G.shape
    Gs = G * np.sqrt(w)[:, :, None, None]
    A = Gs.reshape(nc, nq, nn * 3)
    M = np.matmul(A.transpose(0, 2, 1), A).reshape(nc, nn, 3, nn, 3)  # [a, i, b, j]
    M = M.transpose(0, 1, 3, 2, 4)  # [a, b, i, j]
    B = Gs.transpose(0, 2, 1, 3).reshape(nc, nn, nq * 3)
    S = np.matmul(B, B.transpose(0, 2, 1))  # dNa . dNb
    K = np.multiply(M, lam)
    K += mu * M.swapaxes(-1, -2)
    for i in range(3):
        K[..., i, i] += mu * S
    return K


def _voigt_B(g: np.ndarray) -> np.ndarray:
    """Strain-displacement matrices (m, 6, 3 nn) of spatial gradients `g` (m, nn, 3);
    Voigt order xx, yy, zz, xy, yz, xz with engineering shears."""
    m, nn, _ = g.shape
    B = np.zeros((m, 6, nn, 3))
    for i in range(3):
        B[:, i, :, i] = g[:, :, i]
    for row, (i, j) in zip((3, 4, 5), ((0, 1), (1, 2), (0, 2)), strict=True):
        B[:, row, :, i] = g[:, :, j]
        B[:, row, :, j] = g[:, :, i]
    return B.reshape(m, 6, nn * 3)


_VOIGT = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))
_VI = np.array([p[0] for p in _VOIGT])
_VJ = np.array([p[1] for p in _VOIGT])


def finite_strain(
    G: np.ndarray, w: np.ndarray, u_e: np.ndarray, law: Law, tangent: bool = True
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Return the internal forces (nc, nn, 3), N, the tangent (nc, nn, nn, 3, 3), N/mm (None
    unless `tangent`), the Cauchy stress (nc, nq, 3, 3), MPa, and J (nc, nq) of
    total-Lagrangian elements with reference gradients `G`, weights `w` and nodal
    displacements `u_e` (nc, nn, 3), mm.

    An element turned inside out (J <= 0) gives J <= 0 in the result; the caller cuts the
    increment back.
    """
    nc, nq, nn, _ = G.shape
    F = np.eye(3) + np.matmul(u_e.transpose(0, 2, 1)[:, None], G)  # (nc, nq, 3, 3)
    J = np.linalg.det(F)
    if not np.all(J > 0):
        return np.zeros((nc, nn, 3)), None, np.zeros((nc, nq, 3, 3)), J
    if law.kind != NEO_HOOKEAN:
        lam, mu = constitutive.lame(law.constants["E"], law.constants["nu"])
        return (*_saint_venant_kirchhoff(G, w, F, J, float(lam), float(mu), tangent), J)
    Ff = F.reshape(-1, 3, 3)
    tau, c = constitutive.neo_hookean(Ff, law.constants["C10"], law.constants["D1"])
    g = np.matmul(G, np.linalg.inv(F)).reshape(nc * nq, nn, 3)
    wf = w.reshape(-1)
    force = (wf[:, None, None] * (g @ tau)).reshape(nc, nq, nn, 3).sum(axis=1)  # tau symmetric
    sigma = (tau / J.reshape(-1, 1, 1)).reshape(nc, nq, 3, 3)
    if not tangent:
        return force, None, sigma, J
    B = _voigt_B(g)
    Cv = c[:, _VI[:, None], _VJ[:, None], _VI[None, :], _VJ[None, :]]
    Bw = B * wf[:, None, None]
    Km = (Bw.transpose(0, 2, 1) @ (Cv @ B)).reshape(nc, nq, nn, 3, nn, 3).sum(axis=1)
    Kg = (wf[:, None, None] * (g @ tau @ g.transpose(0, 2, 1))).reshape(nc, nq, nn, nn).sum(axis=1)
    K = Km.transpose(0, 1, 3, 2, 4) + Kg[..., None, None] * np.eye(3)
    return force, K, sigma, J


def _saint_venant_kirchhoff(
    G: np.ndarray, w: np.ndarray, F: np.ndarray, J: np.ndarray, lam: float, mu: float, tangent
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """`finite_strain` of Saint Venant-Kirchhoff elements, the bones under NLGEOM, in the
    reference configuration (deformation gradients `F`, their determinants `J`): with
    P_a = F G_a and S = lambda tr(E) I + 2 mu E,
    f_a = sum_q w F S G_a and
    K_aibj = sum_q w [lambda P_ai P_bj + mu P_bi P_aj + mu (G_a . G_b) b_ij + (G_a . S G_b) d_ij],
    b = F F^T: the tangent of the spatial form (moduli and Voigt matrices, as the
    neo-Hookean elements take it) in a quarter of its products."""
    nc, nq, nn, _ = G.shape
    Ft = F.transpose(0, 1, 3, 2)
    E = 0.5 * (Ft @ F - np.eye(3))
    S = 2.0 * mu * E
    S += lam * np.trace(E, axis1=2, axis2=3)[..., None, None] * np.eye(3)
    GS = G @ S  # (nc, nq, nn, 3): (S G_a)^T
    force = np.einsum("cq,cqaj->caj", w, GS @ Ft)
    sigma = F @ S @ Ft / J[..., None, None]
    if not tangent:
        return force, None, sigma
    P = G @ Ft  # (nc, nq, nn, 3): (F G_a)^T
    X = (np.sqrt(w)[..., None, None] * P).reshape(nc, nq, nn * 3)
    PP = np.ascontiguousarray(X.transpose(0, 2, 1)) @ X  # [a i, b j]: sum w P_ai P_bj
    PP = np.ascontiguousarray(PP.reshape(nc, nn, 3, nn, 3).transpose(0, 1, 3, 2, 4))
    K = lam * PP  # [a, b, i, j]
    K += mu * PP.swapaxes(-1, -2)  # P_bi P_aj = P_aj P_bi
    # the terms of a scalar per node pair times a tensor per Gauss point, in one product:
    # sum_q (G_a . G_b) (mu w b) + (G_a . S G_b) (w I)
    Gt = G.transpose(0, 1, 3, 2)
    scalars = np.concatenate([G @ Gt, GS @ Gt], axis=1).reshape(nc, 2 * nq, nn * nn)
    eye = np.broadcast_to(w[..., None, None] * np.eye(3), (nc, nq, 3, 3))
    tensors = np.concatenate([(mu * w)[..., None, None] * (F @ Ft), eye], axis=1)
    K += (
        np.ascontiguousarray(scalars.transpose(0, 2, 1)) @ tensors.reshape(nc, 2 * nq, 9)
    ).reshape(nc, nn, nn, 3, 3)
    return force, K, sigma


class SolidAssembler:
    """The solid part of a model: node-pair pattern, slots of every element block in it,
    and the kernels that fill it.

    `nodes` (n, 3), mm; `blocks` the element blocks. `linear_data()` returns the constant
    stiffness of the small-strain elements; `nonlinear(u)` the internal forces and tangent
    of the others at displacement `u` (n, 3), mm.
    """

    def __init__(self, nodes: np.ndarray, blocks: list[SolidBlock]) -> None:
        self.nodes = np.asarray(nodes, dtype=float)
        self.blocks = blocks
        self.n_nodes = len(self.nodes)
        self.indptr, self.indices = self._pattern()
        # every node pair (a, b) of an element is scattered, both halves of the symmetric
        # element matrix: on the coarse wrist, mirroring a half afterwards (a gather over
        # the whole matrix) took 0.25 s an assembly, scattering the other half takes 0.05
        self.slots = [self._slots(b.connectivity) for b in blocks]
        self.inverted = ""  # the element `nonlinear` found turned inside out, for messages
        # reference gradients of the finite-strain elements (the cartilage, and under NLGEOM
        # every block) are kept: they are re-used at every Newton iteration
        self._reference: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for k, block in enumerate(blocks):
            if not block.law.is_linear:
                self._reference[k] = reference_gradients(
                    block.shape, self.nodes[block.connectivity], block
                )

    @property
    def n_blocks(self) -> int:
        """Number of 3 x 3 blocks in the pattern."""
        return len(self.indices)

    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        rows = [b.connectivity.ravel() for b in self.blocks]
        cols = [
            np.repeat(np.arange(len(b.connectivity)), b.connectivity.shape[1]) for b in self.blocks
        ]
        offsets = np.cumsum([0] + [len(b.connectivity) for b in self.blocks])
        incidence = sp.csr_matrix(
            (
                np.ones(sum(len(r) for r in rows), dtype=np.float32),
                (
                    np.concatenate([[], *rows]).astype(np.int64),  # no solids: springs only
                    np.concatenate(
                        [[], *(c + o for c, o in zip(cols, offsets, strict=False))]
                    ).astype(np.int64),
                ),
            ),
            shape=(self.n_nodes, offsets[-1]),
        )
        # every node has its diagonal block, also nodes in no element (spring ends)
        graph = (incidence @ incidence.T + sp.identity(self.n_nodes, format="csr")).tocsr()
        graph.sort_indices()
        return graph.indptr.astype(np.int64), graph.indices.astype(np.int32)

    def _slots(self, connectivity: np.ndarray) -> np.ndarray:
        """Slot (ne, nn nn) in the pattern of each element's node pairs (a, b), row by row."""
        row_of = np.repeat(np.arange(self.n_nodes, dtype=np.int64), np.diff(self.indptr))
        pattern_keys = row_of * self.n_nodes + self.indices
        ne, nn = connectivity.shape
        dtype = np.int32 if self.n_blocks < 2**31 else np.int64
        slots = np.empty((ne, nn * nn), dtype=dtype)
        for part in _chunks(ne, nn * nn * 16):
            c = connectivity[part].astype(np.int64)
            keys = c[:, :, None] * self.n_nodes + c[:, None, :]
            slots[part] = np.searchsorted(pattern_keys, keys.reshape(len(c), nn * nn))
        return slots

    def empty_data(self) -> np.ndarray:
        """Return zeroed matrix data (n_blocks, 3, 3)."""
        return np.zeros((self.n_blocks, 3, 3))

    def scatter(self, data: np.ndarray, slots: np.ndarray, K: np.ndarray) -> None:
        """Add element blocks `K` (nc, nn, nn, 3, 3) at `slots` (nc, nn nn), the node pairs
        (a, b) row by row, into `data`."""
        flat = (slots.astype(np.int64)[:, :, None] * 9 + np.arange(9)).ravel()
        np.add.at(data.reshape(-1), flat, K.reshape(-1))

    def matrix(self, data: np.ndarray) -> sp.bsr_matrix:
        """Return the BSR matrix (3 n, 3 n), N/mm, with these block values."""
        n = 3 * self.n_nodes
        return sp.bsr_matrix((data, self.indices, self.indptr), shape=(n, n))

    def linear_data(self) -> np.ndarray:
        """Return the summed stiffness data of the small-strain linear-elastic blocks."""
        data = self.empty_data()
        for k, block in enumerate(self.blocks):
            if not block.law.is_linear:
                continue
            lam, mu = constitutive.lame(block.law.constants["E"], block.law.constants["nu"])
            nn, nq = block.shape.n_nodes, len(block.shape.weights)
            for part in _chunks(
                len(block.connectivity), nn * nn * 9 * 8 * 4 + nq * nn * 3 * 8 * 3
            ):
                G, w = reference_gradients(
                    block.shape, self.nodes[block.connectivity[part]], block
                )
                K = small_strain_stiffness(G, w, lam, mu)
                self.scatter(data, self.slots[k][part], K)
        return data

    def nonlinear(
        self, u: np.ndarray, tangent: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None, float]:
        """Return the internal force (n, 3), N, and tangent data of the finite-strain
        blocks at displacements `u` (n, 3), mm, and the smallest volume ratio J among their
        Gauss points (<= 0 when an element turned inside out: `inverted` then names it)."""
        force = np.zeros((self.n_nodes, 3))
        data = self.empty_data() if tangent else None
        j_min = np.inf
        self.inverted = ""
        for k, (G, w) in self._reference.items():
            block = self.blocks[k]
            nn = block.shape.n_nodes
            for part in _chunks(len(G), G.shape[1] * (nn * nn * 9 * 8 * 3 + 6 * nn * 3 * 8 * 2)):
                conn = block.connectivity[part]
                f, K, _, J = finite_strain(G[part], w[part], u[conn], block.law, tangent)
                j_min = min(j_min, float(J.min()))
                if j_min <= 0:
                    worst = np.arange(len(G))[part][
                        np.argmin(J.reshape(len(conn), -1).min(axis=1))
                    ]
                    self.inverted = f"element {block.element_ids[worst]} of {block.name}"
                    return force, data, j_min
                np.add.at(force, conn.ravel(), f.reshape(-1, 3))
                if tangent:
                    self.scatter(data, self.slots[k][part], K)
        return force, data, j_min

    def stresses(self, u: np.ndarray) -> list[np.ndarray]:
        """Return the Cauchy stress at the Gauss points of every block (ne, nq, 3, 3), MPa,
        at displacements `u` (n, 3), mm."""
        out = []
        for k, block in enumerate(self.blocks):
            nn, nq = block.shape.n_nodes, len(block.shape.weights)
            sigma = np.empty((len(block.connectivity), nq, 3, 3))
            for part in _chunks(len(sigma), nq * nn * 3 * 8 * 4):
                conn = block.connectivity[part]
                if block.law.is_linear:
                    G, _ = reference_gradients(block.shape, self.nodes[conn], block)
                    grad = np.einsum("cai,cqaj->cqij", u[conn], G)
                    eps = 0.5 * (grad + grad.transpose(0, 1, 3, 2))
                    lam, mu = constitutive.lame(
                        block.law.constants["E"], block.law.constants["nu"]
                    )
                    tr = np.trace(eps, axis1=2, axis2=3)[..., None, None]
                    sigma[part] = lam * tr * np.eye(3) + 2 * mu * eps
                else:
                    G, w = self._reference[k]
                    _, _, sigma[part], _ = finite_strain(
                        G[part], w[part], u[conn], block.law, False
                    )
            out.append(sigma)
        return out
