"""An `FEModel` compiled once for the embedded solver: plain index arrays and the assembled
pieces that Newton and the increment control work over.

`compile_model` turns the model's named sets, surfaces, ties, frames, equations, springs,
connectors and contact pairs into a frozen `CompiledModel`:

- the unknowns: the nodes that keep them (`retained`: tied slaves are eliminated, their
  displacement interpolated from the master face's nodes) and u = T q (3 n, 3 r), which
  also turns the unknowns of nodes in a local frame (``*TRANSFORM``) into components along
  its axes and eliminates the dependent term of every equation (``*EQUATION``);
- the solids' assembler with its constant (linear) part, the springs (rigid connectors as
  penalty springs of the model's stiffness), the contact pairs;
- the stabilisation of bodies held only by contact or one-way springs: which nodes, how
  stiff, grouped by body;
- the linear solver chosen for the size.

Nothing in it changes during a solve; what does (the log, the stabilisation's scale, what
one increment tells the next) is the solve's `Progress`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from vsurgery.errors import ModelError, SolverError
from vsurgery.fe import materials
from vsurgery.fe.model import FEModel
from vsurgery.solvers.embedded import NAME
from vsurgery.solvers.embedded import contact as contact_mod
from vsurgery.solvers.embedded.assembly import (
    NEO_HOOKEAN,
    SAINT_VENANT_KIRCHHOFF,
    SMALL_STRAIN,
    Law,
    SolidAssembler,
    SolidBlock,
)
from vsurgery.solvers.embedded.holding import holding, listing
from vsurgery.solvers.embedded.linsolve import LinearSolver, choose_method
from vsurgery.solvers.embedded.shape import FACE_SHAPES, SHAPES
from vsurgery.solvers.embedded.springs import SpringGroup, Springs
from vsurgery.solvers.solution import Increment

#: The solve's log keeps the name it always had: the solver module's.
log = logging.getLogger("vsurgery.solvers.embedded.solver")

#: Force tolerance of the step unless the model's step gives one (`Step.force_tolerance`).
FORCE_TOLERANCE = 1e-4


@dataclass
class _Timer:
    seconds: dict[str, float] = field(default_factory=dict)

    def add(self, what: str, start: float) -> None:
        self.seconds[what] = self.seconds.get(what, 0.0) + time.perf_counter() - start


@dataclass
class Progress:
    """What a solve accumulates as it goes.

    log : every message, in order; timer : seconds by stage; solve_records : each linear
    solve's record; increments : each increment tried; force_scales : each converged
    increment's force scale, N; first_correction : the last increment's first Newton
    correction and its time increment (the next one's first guess); internal : the
    elastic forces (n, 3), N, at the last converged state; stab_scale : the
    stabilisation's stiffness as a share of its initial one; force_tolerance : the
    current step's; solid_energy : the strain energy so far; max_share : the largest
    stabilisation energy share so far.
    """

    internal: np.ndarray
    log: list[str] = field(default_factory=list)
    timer: _Timer = field(default_factory=_Timer)
    solve_records: list = field(default_factory=list)
    increments: list[Increment] = field(default_factory=list)
    force_scales: list[float] = field(default_factory=list)
    first_correction: tuple[np.ndarray, float] | None = None
    stab_scale: float = 1.0
    force_tolerance: float = FORCE_TOLERANCE
    solid_energy: float = 0.0
    max_share: float = 0.0

    def say(self, message: str) -> None:
        """Log `message`: at INFO, or at DEBUG when it is indented (a Newton iteration's
        detail under its increment), so that a command shows one line an increment."""
        self.log.append(message)
        log.log(logging.DEBUG if message.startswith(" ") else logging.INFO, "%s", message)


@dataclass(frozen=True)
class Loading:
    """A step's targets: nodal forces (n, 3), N, and prescribed displacements (n, 3), mm,
    with their mask (n, 3)."""

    forces: np.ndarray
    prescribed: np.ndarray
    mask: np.ndarray


@dataclass(frozen=True, eq=False)
class CompiledModel:
    """A model as the embedded solver works on it (see the module).

    nodes : (n, 3) mm, the reference coordinates after ``ADJUST``
    retained : (r,) the nodes that keep unknowns; slaves : (n,) bool, the tied ones
    node_T : (n, r) the tie interpolation; T : (3 n, 3 r) u = T q, or None for u = q, and
        T_t its transpose, both of 3 x 3 blocks (a product of block matrices is an order of
        magnitude faster than of their scalar forms: 0.08 against 1.1 s on the coarse wrist)
    frames : (n, 3, 3) each node's frame; dependents : (n, 3) bool, equations' dependents
    stab_nodes : (n,) bool, the nodes of bodies held only by contact or one-way springs;
        stab_stiffness : (n,) N/mm, their stabilisation; stab_groups : their nodes, by body
    viscous : the model asks for its own stabilisation (viscous, settled at each step's
        end) rather than the solver's (to ground, ramped off over each step)
    diagonal : (n,) the slots of the diagonal blocks in the assembler's pattern
    part_of_node : (n,) each node's part (element block), for messages
    """

    model: FEModel
    nodes: np.ndarray
    blocks: tuple[SolidBlock, ...]
    assembler: SolidAssembler
    linear_data: np.ndarray
    springs: Springs | None
    connector_names: frozenset[str]
    contacts: tuple[contact_mod.PenaltyContact, ...]
    retained: np.ndarray
    slaves: np.ndarray
    node_T: sp.csr_matrix
    T: sp.bsr_matrix | None
    T_t: sp.bsr_matrix | None
    frames: np.ndarray
    dependents: np.ndarray
    stab_nodes: np.ndarray
    stab_stiffness: np.ndarray
    stab_groups: tuple[np.ndarray, ...]
    viscous: bool
    diagonal: np.ndarray
    linear: LinearSolver
    symmetric: bool
    part_of_node: np.ndarray

    def reduce(self, vector: np.ndarray) -> np.ndarray:
        """Return nodal vectors (n, 3) as the unknowns' (3 r,): T^T v."""
        flat = vector.ravel()
        return flat if self.T is None else self.T_t @ flat

    def expand(self, reduced: np.ndarray) -> np.ndarray:
        """Return the unknowns (3 r,) as nodal vectors (n, 3): T q."""
        return (reduced if self.T is None else self.T @ reduced).reshape(-1, 3)

    def reduce_matrix(self, K: sp.bsr_matrix) -> sp.bsr_matrix:
        """Return a matrix (3 n, 3 n) over the nodes' components as one over the unknowns
        (3 r, 3 r): T^T K T, of 3 x 3 blocks."""
        return K if self.T is None else self.T_t @ (K @ self.T)

    def local(self, u: np.ndarray) -> np.ndarray:
        """Return the components (n, 3) of nodal vectors `u` (n, 3) in each node's frame."""
        return np.einsum("nij,nj->ni", self.frames, u)

    def part_at(self, node: int) -> str:
        """The part (element block) node `node` belongs to, for messages."""
        return str(self.part_of_node[node]) or f"node {node + 1}"

    def loading(self, step, say) -> Loading:
        """Return `step`'s forces and prescribed displacements; `say` logs what it finds."""
        n = self.model.n_nodes
        forces = np.zeros((n, 3))
        for load in step.loads:
            np.add.at(forces, load.nodes, load.forces)
        for p in step.pressures:
            forces += self._pressure(p.surface, p.magnitude)
        prescribed = np.zeros((n, 3))
        mask = np.zeros((n, 3), dtype=bool)
        for bc in step.boundaries:
            nodes = self.model.node_set(bc.nodes)
            mask[np.ix_(nodes, bc.axes)] = True
            prescribed[np.ix_(nodes, bc.axes)] = bc.value
        mask |= self.dependents  # their unknowns carry nothing: held at zero
        overlap = (mask & self.slaves[:, None]).any(axis=1)
        if overlap.any():
            # a tied slave has no unknowns of its own: it follows its master face, whose
            # nodes on the same support carry the same condition
            say(
                f"step {step.name!r}: {int(overlap.sum())} tied slave nodes are also on "
                "boundary conditions; they follow their master faces instead"
            )
            mask[overlap] = False
        return Loading(forces, prescribed, mask)

    def _pressure(self, surface: str, magnitude: float) -> np.ndarray:
        """Nodal forces (n, 3), N, of pressure `magnitude` (MPa) on `surface`, pushing
        against the outward normal, in the reference configuration."""
        forces = np.zeros((self.model.n_nodes, 3))
        for k, faces in self.model.surface_faces(surface).items():
            shape = SHAPES[FACE_SHAPES[k]]
            N = shape.values(shape.points)  # (q, k)
            dN = shape.gradients(shape.points)  # (q, k, 2)
            X = self.nodes[faces]  # (f, k, 3)
            tangents = np.einsum("fki,qkj->fqij", X, dN)
            normal_area = np.cross(tangents[..., 0], tangents[..., 1]) * shape.weights[:, None]
            f = -magnitude * np.einsum("qk,fqi->fki", N, normal_area)
            np.add.at(forces, faces.ravel(), f.reshape(-1, 3))
        return forces


def compile_model(
    model: FEModel, linear_solver: str, stabilisation: float, progress: Progress
) -> CompiledModel:
    """Return `model` compiled for a solve (see the module); `progress` gets the log and
    the assembly time. `stabilisation` is the solver's own, used when no step asks for
    one."""
    say = progress.say
    nlgeom = any(s.nlgeom for s in model.steps)
    nodes, moved = _adjusted_nodes(model, say)
    t0 = time.perf_counter()
    blocks = tuple(_block(model, b, nlgeom) for b in model.blocks)
    assembler = SolidAssembler(nodes, list(blocks))
    linear_data = assembler.linear_data()
    progress.timer.add("assembly", t0)
    say(
        f"model: {model.n_nodes} nodes, {model.n_elements} elements in "
        f"{len(model.blocks)} blocks, {assembler.n_blocks} stiffness blocks; "
        f"assembled in {time.perf_counter() - t0:.2f} s"
    )
    springs = _springs(model, nodes, nlgeom, say)
    contacts = _contacts(model, nodes, moved, say)
    retained, node_T, T, slaves = _ties(model, nodes, say)
    frames, T = _frames(model, retained, T, say)
    dependents, T = _equations(model, retained, T, say)
    asked = [s.stabilisation for s in model.steps if s.stabilisation is not None]
    # a stabilisation the model asks for is Abaqus's STABILIZE with a factor: kept as
    # asked (its energy bound only a warning) and viscous, springs to where the nodes
    # were at the last converged increment, kept to the step's end, which is then
    # settled at its full load until they carry less than `SETTLED` of it; the
    # solver's own is weakened to its bound and ramped off over the step
    viscous = bool(asked)
    stab_nodes, stab_stiffness, stab_groups = _stabilisation(
        model, nodes, assembler, linear_data, max(asked) if asked else stabilisation, viscous, say
    )
    n_dof = 3 * len(retained)
    method = linear_solver if linear_solver != "auto" else choose_method(n_dof)
    linear = LinearSolver(
        nodes[retained],
        method,
        bodies=_bodies(model, node_T, say) if method == "amg-cg" else None,
        frames=frames[retained] if model.transforms else None,
    )
    # contact's tangent is not symmetric (`PenaltyContact.evaluate`): SuperLU, PARDISO
    # and AMG take it as it is (their Krylov iterations on a kept preconditioner are
    # then GMRES); CHOLMOD, a Cholesky factorisation, only its symmetric part
    symmetric = not contacts or linear.method == "cholmod"
    say(
        f"linear solver: {linear.method} for {n_dof} DOF"
        + ("" if symmetric else ", unsymmetric contact tangent")
    )
    part_of_node = np.full(len(nodes), "", dtype=object)
    for block in model.blocks:
        part_of_node[block.connectivity.ravel()] = block.part or block.name
    return CompiledModel(
        model=model,
        nodes=nodes,
        blocks=blocks,
        assembler=assembler,
        linear_data=linear_data,
        springs=springs,
        connector_names=frozenset(c.name for c in model.connectors),
        contacts=tuple(contacts),
        retained=retained,
        slaves=slaves,
        node_T=node_T,
        T=None if T is None else T.tobsr((3, 3)),
        T_t=None if T is None else T.T.tobsr((3, 3)),
        frames=frames,
        dependents=dependents,
        stab_nodes=stab_nodes,
        stab_stiffness=stab_stiffness,
        stab_groups=tuple(stab_groups),
        viscous=viscous,
        diagonal=_diagonal_slots(assembler),
        linear=linear,
        symmetric=symmetric,
        part_of_node=part_of_node,
    )


def _adjusted_nodes(model: FEModel, say) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The reference coordinates with each contact pair's slave nodes moved onto the
    master as ``ADJUST`` does (a strain-free change of the geometry; displacements are
    measured from the moved nodes): those within its adjust distance and every one that
    overcloses it (the CalculiX manual, *CONTACT PAIR: "penetration is interpreted as a
    negative clearance and consequently all penetrating nodes are always adjusted"), or
    those of its node set to adjust, whatever their gap. Also return, by pair, the (n,)
    mask of the nodes moved."""
    nodes = np.array(model.nodes, dtype=float)
    moved: dict[str, np.ndarray] = {}
    reach = float(np.linalg.norm(np.ptp(nodes, axis=0)))  # mm, the model's size
    for pair in model.contacts:
        if pair.adjust <= 0 and pair.adjust_nodes is None:
            continue
        slave = np.unique(
            np.concatenate([f.ravel() for f in model.surface_faces(pair.slave).values()])
        )
        if pair.adjust_nodes is not None:
            slave = np.intersect1d(slave, model.node_set(pair.adjust_nodes))
        master = contact_mod.MasterSurface(model.surface_faces(pair.master))
        a, b = nodes[master.triangles[:, 0]], nodes[master.triangles[:, 1]]
        radius = 2.0 * np.linalg.norm(b - a, axis=1).max() + (
            pair.adjust if pair.adjust_nodes is None else reach
        )
        tri, _, gap, normal, _ = contact_mod.project(nodes[slave], nodes, master.triangles, radius)
        near = (tri >= 0) & (gap != 0) & ((gap <= pair.adjust) | (pair.adjust_nodes is not None))
        nodes[slave[near]] -= gap[near, None] * normal[near]
        moved[pair.name] = np.isin(np.arange(len(nodes)), slave[near])
        say(
            f"contact {pair.name!r}: {int(near.sum())} slave nodes "
            + (
                f"of node set {pair.adjust_nodes!r}"
                if pair.adjust_nodes is not None
                else f"within the adjust distance {pair.adjust:g} mm or overclosed"
            )
            + " moved onto the master (largest move "
            f"{float(np.abs(gap[near]).max(initial=0.0)):.3g} mm)"
        )
    return nodes, moved


def _block(model: FEModel, block, nlgeom: bool) -> SolidBlock:
    material = model.block_material(block)
    if material.model == materials.NEO_HOOKEAN:
        law = Law(NEO_HOOKEAN, dict(material.constants))
    elif material.model != materials.LINEAR_ELASTIC:
        raise SolverError(
            f"solver {NAME!r} cannot evaluate material {material.name!r} (element block "
            f"{block.name!r}): its model {material.model!r} is not one the solver "
            f"implements ({materials.LINEAR_ELASTIC}, {materials.NEO_HOOKEAN}); solve the "
            "model with a solver that evaluates it (`vsurgery plugins` lists the solvers)"
        )
    elif nlgeom:
        law = Law(SAINT_VENANT_KIRCHHOFF, dict(material.constants))
    else:
        law = Law(SMALL_STRAIN, dict(material.constants))
    return SolidBlock(block.name, block.element, block.connectivity, block.ids, law)


def _springs(model: FEModel, nodes: np.ndarray, nlgeom: bool, say) -> Springs | None:
    groups = [
        SpringGroup(s.name, np.asarray(s.nodes), np.asarray(s.elongation), np.asarray(s.force))
        for s in model.springs
    ]
    for c in model.connectors:
        groups.append(
            SpringGroup(
                c.name,
                np.asarray(c.nodes),
                np.array([-1.0, 1.0]),
                np.array([-c.stiffness, c.stiffness]),
            )
        )
        say(f"  rigid connectors {c.name!r}: {len(c)} links, penalty {c.stiffness:g} N/mm")
    if not groups:
        return None
    return Springs(groups, nodes, follow=nlgeom)


def _contacts(
    model: FEModel, nodes: np.ndarray, moved: dict[str, np.ndarray], say
) -> list[contact_mod.PenaltyContact]:
    pairs = []
    for pair in model.contacts:
        interaction = model.interaction(pair.interaction)
        kt = interaction.stick_stiffness or interaction.stiffness
        slave = model.surface_faces(pair.slave)
        master = model.surface_faces(pair.master)
        cp = contact_mod.PenaltyContact(
            pair.name,
            slave,
            master,
            nodes,
            interaction.stiffness,
            interaction.friction,
            kt,
            pair.adjust,
            pair.clearance,
            moved.get(pair.name),
            interaction.pressure_table,
            strain_free=pair.overclosure == "strain-free",
        )
        pairs.append(cp)
        say(
            f"  contact {pair.name!r}: {len(cp)} slave Gauss points on "
            f"{cp.master_triangles} master triangles; "
            + (
                f"penalty {interaction.stiffness:g} MPa/mm"
                if interaction.pressure_table is None
                else f"pressure table of {len(interaction.pressure_table)} points"
            )
            + f", friction {interaction.friction:g}, stick stiffness {kt:g} MPa/mm"
            + (
                " (the normal penalty: the model leaves it open)"
                if interaction.stick_stiffness is None
                else ""
            )
            + (
                f"; {cp.adjusted} slave points facing the master start at the clearance "
                f"{pair.clearance:g} mm"
                if pair.clearance is not None
                else f"; {cp.adjusted} overclosed slave points start touching, unloaded"
                if pair.overclosure == "strain-free"
                else f"; {cp.adjusted} slave points on adjusted faces start touching"
            )
        )
    return pairs


def tie_constraints(model: FEModel) -> tuple[np.ndarray, sp.csr_matrix, np.ndarray]:
    """Return (retained (r,), node_T (n, r), slaves (n,) bool): how the solver binds the
    model's tied slave nodes to their master faces, u = node_T u[retained] (`_ties`, at the
    nodes as it adjusts them). The CalculiX back end writes the same as *EQUATION, so
    that both solvers solve one model."""
    nodes, _ = _adjusted_nodes(model, lambda _: None)
    retained, node_T, _, slaves = _ties(model, nodes, lambda _: None)
    return retained, node_T, slaves


def _ties(model: FEModel, nodes: np.ndarray, say):
    """Return (retained (r,), node_T (n, r), T (3 n, 3 r) or None, slaves (n,) bool):
    u = T q over the retained nodes, eliminating tied slaves."""
    n = model.n_nodes
    C = sp.identity(n, format="lil")
    slaves = np.zeros(n, dtype=bool)
    for tie in model.ties:
        slave_nodes = np.unique(
            np.concatenate([f.ravel() for f in model.surface_faces(tie.slave).values()])
        )
        s, m, w = contact_mod.tie_weights(
            slave_nodes, model.surface_faces(tie.master), nodes, tie.tolerance
        )
        fresh = ~slaves[s]
        if (~fresh).any():
            say(
                f"  tie {tie.name!r}: {int((~fresh).sum())} slave nodes already tied "
                "elsewhere, kept there"
            )
        s, m, w = s[fresh], m[fresh], w[fresh]
        slaves[s] = True
        rows = np.repeat(s, m.shape[1])
        tie_matrix = sp.csr_matrix((w.ravel(), (rows, m.ravel())), shape=(n, n))
        keep = sp.diags((~np.isin(np.arange(n), s)).astype(float))
        C = (keep @ C + tie_matrix @ C).tolil()
        say(
            f"  tie {tie.name!r}: {len(s)} of {len(slave_nodes)} slave nodes bound exactly to "
            f"the master faces (within {tie.tolerance:g} mm)"
        )
    C = C.tocsr()
    # a master node that is itself a slave of another tie: substitute until none is
    for _ in range(5):
        if not slaves.any() or C[:, slaves].nnz == 0:
            break
        keep = sp.diags((~slaves).astype(float))
        C = (C @ keep + C[:, slaves] @ C[slaves]).tocsr()
    if slaves.any() and C[:, slaves].nnz:
        raise ModelError("ties chain into a loop: a slave node depends on itself")
    retained = np.flatnonzero(~slaves)
    node_T = C[:, retained].tocsr()
    T = sp.kron(node_T, sp.identity(3), format="csr") if slaves.any() else None
    return retained, node_T, T, slaves


def _frames(model: FEModel, retained: np.ndarray, T, say):
    """Return (frames (n, 3, 3), T): the unknowns of nodes in a local frame
    (``*TRANSFORM``) turned into components along its axes, so that T (3 n, 3 r) maps
    local components q to global displacements, u = T q, and the boundary conditions fix
    components of q."""
    frames = model.node_frames()
    if not model.transforms:
        return frames, T
    r = len(retained)
    rotation = sp.bsr_matrix(
        (frames[retained].transpose(0, 2, 1), np.arange(r), np.arange(r + 1)),
        shape=(3 * r, 3 * r),
    ).tocsr()
    T = rotation if T is None else (T @ rotation).tocsr()
    say(
        f"local frames: {len(model.transforms)} node set(s) hold their boundary "
        "conditions along their own axes"
    )
    return frames, T


def _equations(model: FEModel, retained: np.ndarray, T, say):
    """Return (dependents (n, 3) bool, T): the dependent (first) term of every equation
    (``*EQUATION``) eliminated, its unknown kept and held at zero, and u = T E q giving
    the dependent component as the combination of the others' (E the identity but for the
    dependents' rows), in the components along each node's frame."""
    dependents = np.zeros((model.n_nodes, 3), dtype=bool)
    if not model.equations:
        return dependents, T
    column = np.full(model.n_nodes, -1)
    column[retained] = np.arange(len(retained))
    r3 = 3 * len(retained)
    E = sp.identity(r3, format="lil")
    for eq in model.equations:
        if (column[eq.nodes] < 0).any():
            raise ModelError(
                f"equation {eq.name!r} names a node that a tie binds to its master; "
                "constrain the master's nodes instead"
            )
        dofs = 3 * column[eq.nodes] + eq.axes
        E[dofs[0], dofs[0]] = 0.0
        for dof, c in zip(dofs[1:], eq.coefficients[1:], strict=True):
            E[dofs[0], dof] = -c / eq.coefficients[0]
        dependents[eq.nodes[0], eq.axes[0]] = True
    E = E.tocsr()
    T = E if T is None else (T @ E).tocsr()
    say(f"equations: {len(model.equations)} dependent components eliminated (*EQUATION)")
    return dependents, T


def _bodies(model: FEModel, node_T: sp.csr_matrix, say) -> np.ndarray | None:
    """Return (r,) the body of every retained node, numbered from 0: the parts that
    elements and ties hold together (contact, springs and connectors do not), or None
    for a model of one body."""
    from scipy.sparse.csgraph import connected_components

    n = model.n_nodes
    first = np.concatenate(
        [np.repeat(b.connectivity[:, 0], b.connectivity.shape[1]) for b in model.blocks]
    )
    other = np.concatenate([b.connectivity.ravel() for b in model.blocks])
    graph = sp.csr_matrix((np.ones(len(first)), (first, other)), shape=(n, n))
    graph = abs(node_T).T @ (graph + graph.T) @ abs(node_T)
    count, labels = connected_components(graph, directed=False)
    if count > 1:
        say(f"bodies: {count} parts joined only by contact, springs or connectors")
    return labels if count > 1 else None


def _stabilisation(model, nodes, assembler, linear_data, factor: float, viscous: bool, say):
    """Return (stab_nodes (n,) bool, stab_stiffness (n,) N/mm, their nodes by body) for
    the bodies held only by contact or one-way springs: `factor` times the body's mean
    diagonal stiffness on each of their nodes."""
    held = holding(model)
    if held.free:
        raise SolverError(
            f"part(s) {listing(held.free)} are free: no boundary condition, tie, "
            "connector, spring or contact joins them to a support"
        )
    stab_nodes = np.zeros(model.n_nodes, dtype=bool)
    stab_stiffness = np.zeros(model.n_nodes)
    stab_groups: list[np.ndarray] = []
    if not held.conditional:
        return stab_nodes, stab_stiffness, stab_groups
    if factor <= 0:
        raise SolverError(
            f"part(s) {listing(held.conditional)} are held only by contact or one-way "
            "springs, which carry nothing until they engage, and stabilisation is off: "
            "the static problem is singular"
        )
    _, data, _ = assembler.nonlinear(np.zeros_like(nodes))
    diag = assembler.matrix(linear_data + data).diagonal().reshape(-1, 3).mean(axis=1)
    for k, name in enumerate(held.bodies):
        if name not in held.conditional:
            continue
        body = np.flatnonzero(held.node_body == k)
        stab_groups.append(body)
        stab_nodes[body] = True
        # a body of nodes in no element (spring ends) takes the model's mean stiffness
        mean = diag[body].mean() if diag[body].mean() > 0 else diag[diag > 0].mean()
        stab_stiffness[body] = factor * mean
    say(
        f"stabilisation: body(ies) {listing(held.conditional)} are held only by contact "
        f"or one-way springs; soft springs of {factor:g} x the body's mean diagonal "
        "stiffness on each of their nodes, "
        + (
            "viscous (to the last converged increment), settled at each step's end"
            if viscous
            else "to ground, ramped down to zero over each step"
        )
    )
    return stab_nodes, stab_stiffness, stab_groups


def _diagonal_slots(assembler: SolidAssembler) -> np.ndarray:
    """Return (n,) the slot of each node's diagonal block in the assembler's pattern."""
    row = np.repeat(np.arange(assembler.n_nodes), np.diff(assembler.indptr))
    slot = np.flatnonzero(row == assembler.indices)
    return slot[np.argsort(row[slot])]
