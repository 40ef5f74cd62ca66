"""Hold what a solver returns, and write it as ``solution.vtu`` and ``solution.json``.

Every solver back end (embedded, CalculiX, a plugin's) returns a `Solution` of the model it
solved, at the end of its last step, and both files are written from it by the same code,
so results look alike whichever solver ran. Units: mm, N, MPa.

Stress and strain components are in the order (xx, yy, zz, xy, yz, zx) (VTK's and
CalculiX's ``.frd`` order; tensor shear components, not engineering strains).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType

import numpy as np

from vsurgery.errors import ModelError
from vsurgery.fe.model import FEModel
from vsurgery.fe.vtk import write_vtu
from vsurgery.io import write_json

#: Indices of (xx, yy, zz, xy, yz, zx) in a symmetric 3 x 3 tensor.
_VOIGT = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))


def tensor(voigt: np.ndarray) -> np.ndarray:
    """Return (..., 3, 3) symmetric tensors from (..., 6) components (xx yy zz xy yz zx)."""
    voigt = np.asarray(voigt, dtype=float)
    full = np.empty((*voigt.shape[:-1], 3, 3))
    for k, (i, j) in enumerate(_VOIGT):
        full[..., i, j] = full[..., j, i] = voigt[..., k]
    return full


def _rebuild_solution(values: dict) -> Solution:
    return Solution(**values)


def von_mises(stress: np.ndarray) -> np.ndarray:
    """Return the von Mises equivalent stress (MPa) of (..., 6) stresses (MPa)."""
    s = np.asarray(stress, dtype=float)
    normal = (s[..., 0] - s[..., 1]) ** 2 + (s[..., 1] - s[..., 2]) ** 2
    normal += (s[..., 2] - s[..., 0]) ** 2
    shear = s[..., 3] ** 2 + s[..., 4] ** 2 + s[..., 5] ** 2
    return np.sqrt(0.5 * normal + 3.0 * shear)


def principal(stress: np.ndarray) -> np.ndarray:
    """Return the (..., 3) principal stresses (MPa) of (..., 6) stresses, largest first."""
    return np.linalg.eigvalsh(tensor(stress))[..., ::-1]


def _frozen(array, shape_tail: tuple[int, ...], what: str) -> np.ndarray:
    array = np.array(array, dtype=float)
    if array.shape[1:] != shape_tail:
        raise ModelError(f"solution {what}: shape {array.shape}, expected (n, {shape_tail})")
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class ContactResult:
    """The force the master surface of a contact pair exerts on its slave surface.

    force : (3,) float, N, total contact force on the slave surface
    normal_force : N, the part of it along the contact normals (compressive, >= 0)
    area : mm^2, slave area in contact (where the contact pressure is positive)
    peak_pressure : MPa, the largest contact pressure
    """

    force: np.ndarray
    normal_force: float
    area: float
    peak_pressure: float = float("nan")

    @property
    def shear_force(self) -> float:
        """Magnitude (N) of the force's part tangent to the surface (friction)."""
        total = float(np.linalg.norm(self.force))
        return float(np.sqrt(max(total**2 - self.normal_force**2, 0.0)))


@dataclass(frozen=True)
class Increment:
    """One converged (or failed) increment of a nonlinear solve.

    time : step time at the end of the increment, s; size : its length, s
    iterations : Newton iterations it took; residual : final force residual, N (NaN where
    the solver does not say)
    """

    step: str
    time: float
    size: float
    iterations: int
    converged: bool = True
    residual: float = float("nan")


@dataclass(frozen=True, eq=False)
class Solution:
    """The results of solving an `FEModel`, at the end of its last step.

    solver, version : which back end produced it
    displacement : (nodes, 3) float, mm
    stress : per block of the model, (m, q, 6) float, MPa, Cauchy stress at the q
        integration points of each element (the solver's own quadrature)
    nodal_stress : (nodes, 6) float, MPa, extrapolated from the integration points and
        averaged over the elements that share a node
    reaction_forces : (nodes, 3) float, N, the force the supports exert on each node along
        its prescribed axes (zero along free axes)
    spring_forces : spring-set name -> (s,) float, N, axial force of each spring, positive
        in tension
    connector_forces : connector-set name -> (c,) float, N, axial force of each link
    contact : contact-pair name -> `ContactResult`
    reactions : boundary node-set name -> (3,) float, N, total reaction force of the set
        (`boundary_reactions` computes it from `reaction_forces`)
    increments : the increments of the solve, in order
    log : what the solver reports, one line a message (linear solver, timings, penalty
        stiffnesses, energy shares)
    diagnostics : named numbers (``"stabilisation_energy_share"``, ``"strain_energy"`` in
        N mm, ...)
    """

    solver: str
    version: str
    displacement: np.ndarray
    stress: tuple[np.ndarray, ...]
    nodal_stress: np.ndarray
    reaction_forces: np.ndarray
    spring_forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    connector_forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    contact: Mapping[str, ContactResult] = field(default_factory=dict)
    reactions: Mapping[str, np.ndarray] = field(default_factory=dict)
    increments: tuple[Increment, ...] = ()
    log: tuple[str, ...] = ()
    diagnostics: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "displacement", _frozen(self.displacement, (3,), "displacement"))
        set_(self, "nodal_stress", _frozen(self.nodal_stress, (6,), "nodal stress"))
        set_(self, "reaction_forces", _frozen(self.reaction_forces, (3,), "reaction forces"))
        set_(self, "stress", tuple(_block_stress(s) for s in self.stress))
        for name in ("spring_forces", "connector_forces", "reactions"):
            values = {k: _readonly(v) for k, v in getattr(self, name).items()}
            set_(self, name, MappingProxyType(values))
        set_(self, "contact", MappingProxyType(dict(self.contact)))
        set_(self, "diagnostics", MappingProxyType(dict(self.diagnostics)))
        set_(self, "increments", tuple(self.increments))
        set_(self, "log", tuple(self.log))
        if not len(self.displacement) == len(self.nodal_stress) == len(self.reaction_forces):
            raise ModelError("solution: displacement, nodal stress and reactions differ in size")

    def __reduce__(self):
        """Pickle as the constructor's arguments (the read-only mappings are not
        picklable themselves): a solution crosses processes (a study's workers) and is
        kept on disk by scripts."""
        values = {
            f.name: dict(v) if isinstance(v := getattr(self, f.name), MappingProxyType) else v
            for f in fields(self)
        }
        return (_rebuild_solution, (values,))

    @property
    def von_mises(self) -> np.ndarray:
        """(nodes,) float, MPa, von Mises stress of the nodal stresses."""
        return von_mises(self.nodal_stress)

    @property
    def principal(self) -> np.ndarray:
        """(nodes, 3) float, MPa, principal nodal stresses, largest first."""
        return principal(self.nodal_stress)

    def element_stress(self) -> np.ndarray:
        """(elements, 6) float, MPa, each element's mean integration-point stress, in the
        model's global element order."""
        return np.concatenate([np.zeros((0, 6)), *(s.mean(axis=1) for s in self.stress)])

    def check_matches(self, model: FEModel) -> None:
        """Raise `ModelError` unless this solution's arrays fit `model`."""
        if len(self.displacement) != model.n_nodes:
            raise ModelError(
                f"solution from {self.solver} has {len(self.displacement)} nodes, the model "
                f"{model.n_nodes}"
            )
        sizes = [len(s) for s in self.stress]
        if sizes != [len(b) for b in model.blocks]:
            raise ModelError(f"solution from {self.solver}: stress blocks of sizes {sizes}")


def boundary_reactions(model: FEModel, reaction_forces: np.ndarray) -> dict[str, np.ndarray]:
    """Return the total reaction force (3,) N of every node set that the last step holds,
    from the (nodes, 3) per-node `reaction_forces`. A set's total counts only the axes its
    own boundary conditions prescribe (the axes of the nodes' frames, `FEModel.transforms`;
    zero along the others), so that a node held by two sets (a corner on two symmetry
    planes) is counted in each along that set's axes."""
    axes: dict[str, set[int]] = {}
    for bc in model.steps[-1].boundaries:
        axes.setdefault(bc.nodes, set()).update(bc.axes)
    frames = model.node_frames()
    totals = {}
    for name, held in axes.items():
        nodes = model.node_set(name)
        local = np.einsum("nij,nj->ni", frames[nodes], reaction_forces[nodes])
        local[:, [a for a in range(3) if a not in held]] = 0.0
        totals[name] = np.einsum("nji,nj->i", frames[nodes], local)
    return totals


def held_part(model: FEModel, forces: np.ndarray) -> np.ndarray:
    """Return the part (nodes, 3), global axes, of nodal `forces` (nodes, 3) along the
    axes the last step prescribes at each node (its own frame's, `FEModel.transforms`):
    the reaction forces among a solver's nodal forces."""
    mask = np.zeros((model.n_nodes, 3), dtype=bool)
    for bc in model.steps[-1].boundaries:
        mask[np.ix_(model.node_set(bc.nodes), bc.axes)] = True
    frames = model.node_frames()
    local = np.where(mask, np.einsum("nij,nj->ni", frames, forces), 0.0)
    return np.einsum("nji,nj->ni", frames, local)


def axial_forces(
    model: FEModel, displacement: np.ndarray
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Return the axial force (N, + in tension) of every spring and rigid connector at the
    (nodes, 3) `displacement` (mm): ({spring set: (s,)}, {connector set: (c,)}). A spring's
    force is its curve at its elongation (current minus initial length); a connector's is
    its penalty stiffness times its elongation."""

    def elongation(nodes: np.ndarray) -> np.ndarray:
        initial = model.nodes[nodes[:, 1]] - model.nodes[nodes[:, 0]]
        current = initial + displacement[nodes[:, 1]] - displacement[nodes[:, 0]]
        return np.linalg.norm(current, axis=1) - np.linalg.norm(initial, axis=1)

    springs = {s.name: s.force_at(elongation(s.nodes)) for s in model.springs}
    connectors = {c.name: c.stiffness * elongation(c.nodes) for c in model.connectors}
    return springs, connectors


def _readonly(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


def _block_stress(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    if array.ndim != 3 or array.shape[2] != 6:
        raise ModelError(f"solution stress block: shape {array.shape}, expected (m, q, 6)")
    array.flags.writeable = False
    return array


# -- writers -----------------------------------------------------------------------------
def write_solution_vtu(model: FEModel, solution: Solution, path: str | Path) -> Path:
    """Write ``solution.vtu``: the mesh with displacement, nodal stress, von Mises and
    principal stresses as point data; element mean stress and its von Mises as cell data;
    ``node_id`` and ``element_id`` keep the deck's numbers."""
    solution.check_matches(model)
    element_stress = solution.element_stress()
    return write_vtu(
        model,
        path,
        point_data={
            "displacement": solution.displacement,
            "stress": solution.nodal_stress,
            "von_mises": solution.von_mises,
            "principal_stress": solution.principal,
        },
        cell_data={"stress": element_stress, "von_mises": von_mises(element_stress)},
    )


def solution_record(model: FEModel, solution: Solution) -> dict:
    """Return the content of ``solution.json``: the values the last step's output requests
    ask for, keyed by the deck's node and element numbers, and every force, the increments,
    the log and the diagnostics."""
    solution.check_matches(model)
    step = model.steps[-1]
    nodal = {"U": solution.displacement, "RF": solution.reaction_forces}
    node_print: dict = {}
    element_print: dict = {}
    for request in step.outputs:
        if request.kind == "node":
            nodes = model.node_set(request.set)
            ids = model.node_ids[nodes]
            node_print[request.set] = {
                v: dict(zip(ids.tolist(), nodal[v][nodes].tolist(), strict=True))
                for v in request.variables
            }
        else:
            elements = model.element_set(request.set)
            ids = model.element_ids[elements]
            stress = _integration_point_stress(model, solution, elements)
            element_print[request.set] = {"S": dict(zip(ids.tolist(), stress, strict=True))}
    return {
        "solver": solution.solver,
        "version": solution.version,
        "heading": model.heading,
        "units": {"length": "mm", "force": "N", "stress": "MPa"},
        "stress_components": ["xx", "yy", "zz", "xy", "yz", "zx"],
        "node_print": node_print,
        "element_print": element_print,
        "reactions": dict(solution.reactions),
        "spring_forces": dict(solution.spring_forces),
        "connector_forces": dict(solution.connector_forces),
        "contact": {
            name: {
                "force": c.force,
                "normal_force": c.normal_force,
                "shear_force": c.shear_force,
                "area": c.area,
                "peak_pressure": c.peak_pressure,
            }
            for name, c in solution.contact.items()
        },
        "max_von_mises": float(solution.von_mises.max()) if model.n_nodes else 0.0,
        "increments": [vars(i) for i in solution.increments],
        "diagnostics": dict(solution.diagnostics),
        "log": list(solution.log),
    }


def write_solution_json(model: FEModel, solution: Solution, path: str | Path) -> Path:
    """Write ``solution.json`` (`solution_record`) atomically; return the path."""
    return write_json(path, solution_record(model, solution))


def _integration_point_stress(
    model: FEModel, solution: Solution, elements: np.ndarray
) -> list[list[list[float]]]:
    blocks = model.element_blocks[elements]
    local = elements - model.block_offsets[blocks]
    return [solution.stress[b][i].tolist() for b, i in zip(blocks, local, strict=True)]
