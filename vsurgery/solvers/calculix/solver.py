"""Solve FE models with CalculiX ``ccx``, run as a separate program.

`solve` writes the model's deck (`vsurgery.fe.deck.write_deck`), runs ``ccx -i job`` in a
temporary folder, and reads its ``.dat``, ``.frd`` and ``.sta`` files into a `Solution`.
CalculiX is GPL-licensed: vsurgery only ever runs it as a process, never links it.

The program is ``ccx`` on the PATH, or the one named by ``VSURGERY_CCX``. Threads:
``OMP_NUM_THREADS`` if set, else 1 (the machines this runs on are shared).
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from vsurgery.errors import SolverError
from vsurgery.fe.deck import write_deck
from vsurgery.fe.materials import material_models
from vsurgery.fe.model import Equation, FEModel
from vsurgery.plugins.types import MaterialModel
from vsurgery.solvers.calculix import NAME, results
from vsurgery.solvers.solution import (
    ContactResult,
    Increment,
    Solution,
    axial_forces,
    boundary_reactions,
    held_part,
)

if TYPE_CHECKING:
    from vsurgery.plugins.registry import Registry

CCX_ENV = "VSURGERY_CCX"
INSTALL_HINT = (
    "install CalculiX with 'sudo apt-get install calculix-ccx' (Debian, Ubuntu) or set "
    f"{CCX_ENV} to the ccx program"
)


def find_ccx() -> str | None:
    """Return the path of the ccx program, or None when there is none."""
    named = os.environ.get(CCX_ENV)
    if named:
        return named if Path(named).is_file() and os.access(named, os.X_OK) else None
    return shutil.which("ccx")


def unavailable() -> str | None:
    """Return None when ccx can run here, else what is missing and how to install it."""
    if find_ccx() is None:
        where = f"{CCX_ENV}={os.environ[CCX_ENV]!r}" if os.environ.get(CCX_ENV) else "PATH"
        return f"CalculiX ccx is not installed (not found on {where}); {INSTALL_HINT}"
    return None


@functools.cache
def _version_of(program: str) -> str:
    run = subprocess.run([program, "-v"], capture_output=True, text=True, timeout=30)
    for line in run.stdout.splitlines():
        if "Version" in line:
            return line.split("Version", 1)[1].strip()
    return "unknown"


def version() -> str:
    """Return the version ccx reports (``"2.20"``), or ``"not installed"``."""
    program = find_ccx()
    return _version_of(program) if program else "not installed"


def _ccx() -> str:
    program = find_ccx()
    if program is None:
        raise SolverError(unavailable())
    return program


def solve(
    model: FEModel,
    *,
    registry: Registry | None = None,
    work_dir: str | Path | None = None,
    timeout: float = 3600.0,
) -> Solution:
    """Solve `model` with ccx and return its `Solution` at the end of the last step.

    registry : where the materials' models are looked up (None: the core's own); ccx
        evaluates every model with a deck keyword (`MaterialModel.deck_keyword`) and the
        others are refused by name
    work_dir : keep the deck and ccx's files in this folder (created if needed) instead of
        a temporary one that is removed afterwards
    timeout : seconds before ccx is stopped and a `SolverError` raised
    """
    laws = material_models(model, registry)
    for name, law in laws.items():
        if law.deck_keyword is None:
            raise SolverError(
                f"solver {NAME!r} cannot evaluate material {name!r}: its model {law.name!r} "
                "has no CalculiX keyword (MaterialModel.deck_keyword); solve the model with "
                "a solver that evaluates it"
            )
    program = _ccx()
    if work_dir is not None:
        folder = Path(work_dir)
        folder.mkdir(parents=True, exist_ok=True)
        return _solve_in(model, laws, program, folder, timeout)
    with tempfile.TemporaryDirectory(prefix="vsurgery-ccx-") as tmp:
        return _solve_in(model, laws, program, Path(tmp), timeout)


def _solve_in(
    model: FEModel, laws: dict[str, MaterialModel], program: str, folder: Path, timeout: float
) -> Solution:
    started = time.perf_counter()
    (folder / "job.inp").write_text(write_deck(tied_by_equations(model), laws))
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    env["CCX_NPROC_STIFFNESS"] = env["OMP_NUM_THREADS"]
    try:
        run = subprocess.run(
            [program, "-i", "job"],
            cwd=folder,
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        raise SolverError(f"ccx did not finish within {timeout:.0f} s") from None
    (folder / "job.log").write_text(run.stdout + run.stderr)
    elapsed = time.perf_counter() - started
    increments = results.read_sta(folder / "job.sta")
    _raise_on_failure(run, increments, model)
    return _solution(model, folder, increments, elapsed, _version_of(program))


def tied_by_equations(model: FEModel) -> FEModel:
    """Return `model` with its ties as the *EQUATION constraints the embedded solver binds
    them by (`vsurgery.solvers.embedded.compiled.tie_constraints`): each slave node's
    displacement the master face's shape functions at its projection. ccx's own *TIE
    leaves untied the slave nodes whose normal projection misses every master face (168
    rim nodes on the coarse dorsal wrist deck), which the embedded solver binds. A model
    whose tied nodes carry a boundary condition or a local frame keeps its *TIE cards
    (an equation's components would be the frame's, and its dependent one cannot be held)."""
    if not model.ties:
        return model
    from vsurgery.solvers.embedded.compiled import tie_constraints

    retained, node_T, slaves = tie_constraints(model)
    held = np.zeros(model.n_nodes, dtype=bool)
    for step in model.steps:
        for boundary in step.boundaries:
            held[model.node_set(boundary.nodes)] = True
    for transform in model.transforms:
        held[model.node_set(transform.nodes)] = True
    tied = np.flatnonzero(slaves)
    rows = node_T[tied]  # each tied node's master nodes (columns) and weights
    rows.data[np.abs(rows.data) <= 1e-12] = 0.0
    rows.eliminate_zeros()
    if held[tied].any() or held[retained[rows.indices]].any():
        return model
    equations = []
    for node, start, end in zip(tied, rows.indptr[:-1], rows.indptr[1:], strict=True):
        others, weights = retained[rows.indices[start:end]], rows.data[start:end]
        for axis in range(3):
            equations.append(
                Equation(
                    f"tie-{model.node_ids[node]}-{axis + 1}",
                    np.concatenate([[node], others]),
                    np.full(len(others) + 1, axis),
                    np.concatenate([[1.0], -weights]),
                )
            )
    return replace(model, ties=(), equations=(*model.equations, *equations))


def _raise_on_failure(run, increments, model: FEModel) -> None:
    errors = [line.strip() for line in (run.stdout + run.stderr).splitlines() if "*ERROR" in line]
    if run.returncode == 0 and not errors and "Job finished" in run.stdout:
        return
    last = increments[-1] if increments else None
    where = (
        f"after step {last.step} increment {last.increment} (step time {last.step_time:g} s)"
        if last
        else "before the first converged increment"
    )
    reason = "; ".join(dict.fromkeys(errors)) or f"exit status {run.returncode}"
    raise SolverError(f"ccx failed {where}: {reason}")


def _solution(
    model: FEModel, folder: Path, increments, elapsed: float, ccx_version: str
) -> Solution:
    tables = results.read_dat(folder / "job.dat")
    ids = model.node_ids
    displacement = results.node_table(tables, "displacements", ids)
    _refuse_singular(model, displacement)
    forces = results.node_table(tables, "forces", ids)
    # ccx's RF at a held degree of freedom is the elements' force there, which includes
    # any concentrated load on it (a load across a face that slides along one axis): the
    # supports carry that force less the load
    applied = np.zeros_like(forces)
    for load in model.steps[-1].loads:
        np.add.at(applied, load.nodes, load.forces)
    reaction_forces = held_part(model, forces - applied)
    stress = tuple(results.element_stress(tables, b.name, b.ids) for b in model.blocks)
    nodal_stress = results.read_frd_nodal(folder / "job.frd", "STRESS", ids)
    springs, connectors = axial_forces(model, displacement)
    step_names = [s.name for s in model.steps]
    log = [
        f"CalculiX ccx {ccx_version}: {len(increments)} increments in {elapsed:.2f} s "
        f"(OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', '1')})",
        "ccx: spring forces computed from its displacements and the model's curves",
    ]
    for c in model.connectors:
        log.append(f"ccx: rigid connectors {c.name!r} as springs of {c.stiffness:g} N/mm")
    for i in model.interactions:
        log.append(
            f"ccx: interaction {i.name!r}: penalty {i.stiffness:g} MPa/mm, friction "
            f"{i.friction:g}, stick slope {i.stick_stiffness:g} MPa/mm"
        )
    return Solution(
        solver=NAME,
        version=ccx_version,
        displacement=displacement,
        stress=stress,
        nodal_stress=nodal_stress,
        reaction_forces=reaction_forces,
        reactions=boundary_reactions(model, reaction_forces),
        spring_forces=springs,
        connector_forces=connectors,
        contact=dict(_contact(model, tables)),
        increments=tuple(
            Increment(
                step=step_names[i.step - 1], time=i.step_time, size=i.size, iterations=i.iterations
            )
            for i in increments
        ),
        log=tuple(log),
        diagnostics={"wall_time_s": elapsed},
    )


#: Displacements beyond this many model sizes mean ccx factored a singular matrix: its
#: SPOOLES solve of a free body returns numbers like 4e13 mm without an error.
SINGULAR_FACTOR = 1.0e3


def _refuse_singular(model: FEModel, displacement: np.ndarray) -> None:
    """Raise `SolverError` naming the block that moved most when ccx's displacements are not
    finite or far larger than the model."""
    size = float(np.linalg.norm(np.ptp(model.nodes, axis=0))) or 1.0
    largest = np.abs(displacement).max(axis=1)
    worst = int(np.argmax(largest))
    if np.isfinite(largest[worst]) and largest[worst] <= SINGULAR_FACTOR * size:
        return
    block_of_node = np.full(model.n_nodes, -1)
    for b, block in enumerate(model.blocks):
        block_of_node[block.connectivity.ravel()] = b
    owner = block_of_node[worst]
    where = "a node in no element" if owner < 0 else f"element block {model.blocks[owner].name!r}"
    part = model.blocks[owner].part if owner >= 0 and model.blocks[owner].part else None
    raise SolverError(
        f"ccx returned a displacement of {largest[worst]:.3g} mm on a model {size:.3g} mm "
        f"across, at node {model.node_ids[worst]} ({where}"
        + (f", part {part!r}" if part else "")
        + "): the model is singular; that body is probably free to move (no support, "
        "spring or contact holds it)"
    )


def _contact(model: FEModel, tables: dict) -> Iterator[tuple[str, ContactResult]]:
    """Each pair's force and area from its CF statistics, and its peak pressure from the
    contact stresses at the integration points of its slave faces; none for a pair of a
    tabular law (the writer's node-to-face contact, of which ccx reports no force)."""
    stresses = tables.get(("contact stress", "ALL"))
    for pair in model.contacts:
        if model.interaction(pair.interaction).pressure_table is not None:
            continue  # written node to face, where ccx 2.20 prints no CF (it crashes)
        table = tables.get(("contact", pair.slave.upper()))
        if table is None:  # no contact closed: ccx prints nothing for the pair
            yield (
                pair.name,
                ContactResult(force=np.zeros(3), normal_force=0.0, area=0.0, peak_pressure=0.0),
            )
            continue
        fx, fy, fz, area, normal, _shear = table.rows[0]
        peak = 0.0
        if stresses is not None and len(stresses.rows):
            slave = model.element_ids[model.surface(pair.slave).elements]
            mine = np.isin(stresses.rows[:, 0].astype(np.int64), slave)
            peak = float(stresses.rows[mine, 2].max(initial=0.0))
        yield (
            pair.name,
            ContactResult(
                force=np.array([fx, fy, fz]),
                normal_force=max(-float(normal), 0.0),
                area=float(area),
                peak_pressure=peak,
            ),
        )
