"""Solve an `FEModel` quasi-statically with the embedded implicit solver.

Each step is applied in increments of its step time (loads and prescribed displacements
ramp linearly from the previous step's values to this step's); each increment is solved by
Newton-Raphson with a line search and converges when both

- the force residual at the free degrees of freedom is at most `FORCE_TOLERANCE` (or the
  step's `force_tolerance`) times the
  largest of the applied forces, reactions and internal forces, and
- the energy of the residual along the last correction is at most `newton.ENERGY_TOLERANCE` times
  that of the first correction of the increment, or of the work of the elastic forces over
  the increment where that is larger (after cut-backs the first correction's energy shrinks
  with the square of the increment, the work only in proportion: measured against the first
  alone, a contact point turning from stick to slip and back kept a converged cartilage
  layer iterating at 1e-5 N of residual until the minimum increment);

or when the force residual is down to rounding (`newton.ROUNDING`), as in a body that its supports
move rigidly before it touches anything: it has no force to scale a tolerance by.

An increment that does not converge (too many iterations, a growing residual, an element
turned inside out, a failed linear solve) is cut back to a quarter, down to the step's
minimum increment; then the solve stops with a `SolverError` that names the increment and
keeps the last converged state (`SolverError.last_converged`). An increment that converged
in few iterations lets the next one grow by half, up to the step's maximum. A settling
increment (at the full load, the model's viscous dampers cut: `SETTLING_CUT`) that fails is
not cut back in time, since it has none: its dampers are restored and cut by less, and
`MAX_SETTLING_FAILURES` failures in a row stop the solve, as does settling that leaves
the dampers more than `STALLED_SHARE` of the load, not halved over `SETTLING_PATIENCE`
converged increments.

Ties are exact: each tied slave node is eliminated, its displacement interpolated from the
master face's nodes. Rigid connectors are penalty springs of the model's stated stiffness.

Bodies held only by contact or one-way springs (carpal bones) make the stiffness singular
until contact closes. `stabilisation` adds, for those bodies only, soft springs from every
node to where it was at the start of the step, of stiffness `stabilisation` times the mean
diagonal stiffness of the body's nodes; they ramp down linearly with the step time and are
gone at its end, so the last increment is solved without them. Their energy, as a share of
the strain energy (of solids, springs and contact), is logged at every increment; when it
exceeds `energy_bound` the stabilisation is weakened (down to `WEAKEST_STABILISATION` of its
initial stiffness) and the increment solved again, so the share stays under the bound unless
the stabilisation must carry the load: while bodies move into contact (the first increments
of a wrist, whose joints close under load), or a body nothing else holds (which then fails,
named, once the stabilisation is gone). The largest share is the diagnostic
``stabilisation_energy_share``; the last increment is solved without stabilisation. Slave
nodes within a contact pair's adjust distance or overclosed, or those of its node set to
adjust, are moved onto the master before the first step, as ``ADJUST`` does.

The model is compiled once into index arrays (`vsurgery.solvers.embedded.compiled`); each
increment is solved by `vsurgery.solvers.embedded.newton`; this module is the increment
control over them (`run_steps`) and the results.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from vsurgery import __version__
from vsurgery.errors import SolverError
from vsurgery.fe import materials
from vsurgery.fe.model import FEModel
from vsurgery.solvers.embedded import NAME
from vsurgery.solvers.embedded.compiled import (
    FORCE_TOLERANCE,
    CompiledModel,
    Loading,
    Progress,
    compile_model,
)
from vsurgery.solvers.embedded.holding import brief, holding, listing
from vsurgery.solvers.embedded.newton import (
    MAX_ITERATIONS,
    Diverged,
    Inverted,
    solve_increment,
    system,
)
from vsurgery.solvers.solution import (
    ContactResult,
    Increment,
    Solution,
    boundary_reactions,
    held_part,
)

if TYPE_CHECKING:
    from vsurgery.plugins.registry import Registry

#: An increment that would leave less than this share of itself to the step's end takes
#: the rest too (the wrist's ramp ended on 0.025 s after 0.975 s: a Newton solve spent on
#: a sliver).
SLIVER = 0.25
#: Stabilisation stiffness per node, as a fraction of the body's mean diagonal stiffness,
#: unless the model's step asks for another (`vsurgery.fe.model.Step.stabilisation`).
STABILISATION = 1e-7
#: Largest admissible stabilisation energy, as a share of the strain energy.
ENERGY_BOUND = 0.05
#: A viscous stabilisation (the model's own, `Step.stabilisation`) is settled when the force
#: it carries at the step's end is at most this share of the applied load.
SETTLED = 1e-3
#: The most increments at the step's full load spent settling it.
MAX_SETTLING = 30
#: Each settling increment divides the dampers by up to this: the wrist's distal row, its
#: joints closed from the start, is held about 400 times more stiffly by its dampers at 1e-4
#: of bone's stiffness than by its cartilage; halved, they let it settle by under 1% an
#: increment.
SETTLING_CUT = 8.0
#: ... and by less where a held body moved more than the settling step in the last
#: increment, so that none moves much more in the next: its cartilage takes up the load
#: over a few such steps (cut to 1/500 in three increments, the distal row was let move
#: 1 mm at once into its midcarpal joints and Newton diverged). The step starts at
#: `SETTLING_STEP_MM`, doubles after an increment that converged in at most
#: `EASY_SETTLING` Newton iterations and halves after one that took more than twice that,
#: within `SETTLING_STEP_RANGE`: held at 0.2 mm, the coarse wrist's carpus crept from 95%
#: of the load on its dampers to 83% in three increments, since each moved it 0.2 mm and
#: so left the dampers as they were. After an increment that failed to converge the
#: dampers are restored and cut by less (`_retry_cut`), and the step halved.
SETTLING_STEP_MM = 0.2
SETTLING_STEP_RANGE = (0.05, 3.2)
EASY_SETTLING = 8
#: Settling stops with an error after this many settling increments failed in a row, each
#: solved again with the dampers cut by less (`_retry_cut`): a joint that crushes a
#: cartilage layer whatever the cut (the coarse dorsal wrist's capitate-trapezoid, with two
#: rows of wedges).
MAX_SETTLING_FAILURES = 3
#: The weakest the dampers are made while settling, as a share of the step's own.
WEAKEST_SETTLING = 1e-6
#: Settling stops with an error when the dampers still carry more than
#: `STALLED_SHARE` of the load and that share has not halved over `SETTLING_PATIENCE`
#: converged settling increments: a body so carried is not held without them, and each
#: further increment costs a Newton solve of the whole model. Measured at 5 mm: the dorsal
#: wrist's free-hand push-up went from 73.7 % to 47.0 % in four (before the rule it went
#: on failing for most of an hour); the grips' dampers carry 17 to 49 % at the ramp's end
#: and mostly under 5 % four increments later (the radial construct's: 37.5, 29, 17, 4.6,
#: 0.23 %), but one meshing of the healthy wrist took them from 15.6 % to 12.3 % only,
#: which is why a share this low is let settle on.
STALLED_SHARE = 0.25
SETTLING_PATIENCE = 4
#: The weakest the stabilisation is made to meet `ENERGY_BOUND`, as a share of its initial
#: stiffness: weaker, it no longer held the wrist's carpus while its joints closed (at 4e-4
#: the next correction left 64 N of residual), and the bound is left a warning.
WEAKEST_STABILISATION = 0.02


def run_steps(c: CompiledModel, progress: Progress, energy_bound: float) -> Solution:
    """Solve every step of the compiled model `c`; return the `Solution` at the end of the
    last. Loads and prescribed displacements ramp from the previous step's values."""
    n = c.model.n_nodes
    u = np.zeros((n, 3))
    states = [pair.initial_state() for pair in c.contacts]
    previous = Loading(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3), dtype=bool))
    for step in c.model.steps:
        target = c.loading(step, progress.say)
        u, states = run_step(c, progress, step, previous, target, u, states, energy_bound)
        previous = Loading(target.forces, target.prescribed, target.mask)
    if c.stab_nodes.any():
        progress.say(
            f"stabilisation: largest energy share {100 * progress.max_share:.2f}% of strain "
            f"energy (bound {100 * energy_bound:g}%); "
            + (
                f"the end settled until it carries under {100 * SETTLED:g}% of the load"
                if c.viscous
                else "removed at the end of each step"
            )
        )
        if progress.max_share > energy_bound:
            progress.say(
                "warning: the stabilisation energy exceeded its bound during the step; "
                "the final increment carries none, but the path to it was stabilised"
            )
    return _solution(c, progress, u, states)


def run_step(
    c: CompiledModel,
    progress: Progress,
    step,
    previous: Loading,
    target: Loading,
    u: np.ndarray,
    states,
    energy_bound: float,
):
    """Solve `step` from the converged state `u` (n, 3) mm and contact `states` at the
    end of the step before (`previous` its loading); return its end state. The increment
    control: each increment's size (grown by half after a quick one, cut back to a
    quarter after a failed one, the step's end taken whole rather than leaving a sliver),
    the stabilisation weakened to `energy_bound` or settled at the step's end."""
    progress.force_tolerance = (
        FORCE_TOLERANCE if step.force_tolerance is None else step.force_tolerance
    )
    start_u = u.copy()
    u_last = u
    forces = previous.forces
    # prescribed values ramp from where the dof was at the step's start
    begin_presc = np.where(previous.mask & target.mask, previous.prescribed, c.local(start_u))
    t, dt = 0.0, step.initial_increment
    count = 0
    guess = None
    settling = 0
    dt_done = 0.0  # the last converged increment's, 0 until one has (no predictor)
    retry, cut = False, SETTLING_CUT
    failures = 0  # settling increments failed in a row
    carried_before: list[float] = []  # the dampers' share at each settling increment's start
    inversion = ""  # the last element turned inside out since the last converged increment
    settling_step = SETTLING_STEP_MM
    while t < step.time * (1 - 1e-12) or (
        c.viscous and c.stab_nodes.any() and not _settled(c, progress, u, u_last, forces)
    ):
        if t >= step.time * (1 - 1e-12):  # at the full load, settling
            settling += 1
            if settling > MAX_SETTLING:
                carried = _stab_load(c, progress, u, u_last, forces)
                message = (
                    f"the stabilisation still carries {100 * carried:.2f}% of the load after "
                    f"{MAX_SETTLING} settling increments: a body is not held without it"
                )
                raise _stopped(c, progress, u, states, f"step {step.name!r}: {message}")
            dt = min(dt, step.maximum_increment)
            lam = 1.0
            carried = _stab_load(c, progress, u, u_last, forces)
            if not retry:  # a retry starts from the state already judged
                carried_before.append(carried)
                if _stalled(carried_before):
                    message = (
                        f"settling stalled: the stabilisation still carries "
                        f"{100 * carried:.2f}% of the load (more than "
                        f"{100 * STALLED_SHARE:g}%), against "
                        f"{100 * carried_before[-1 - SETTLING_PATIENCE]:.2f}% "
                        f"{SETTLING_PATIENCE} converged settling increments before (settling "
                        "must halve it over as many): a body is not held without it"
                    )
                    raise _stopped(c, progress, u, states, f"step {step.name!r}: {message}")
            moved = np.linalg.norm(u - u_last, axis=1) * c.stab_nodes  # mm, held bodies only
            cut = _retry_cut(cut) if retry else _settling_cut(float(moved.max()), settling_step)
            progress.stab_scale = max(progress.stab_scale / cut, WEAKEST_SETTLING)
            progress.say(
                f"step {step.name!r}: settling at the full load, the stabilisation "
                f"carrying {100 * carried:.2f}% of it ({c.part_at(int(moved.argmax()))} "
                f"moved {moved.max():.3g} mm in the last increment); dampers cut to "
                f"{progress.stab_scale:.3g} of the step's (settling step {settling_step:g} mm)"
            )
        else:
            dt = _increment_size(step, t, dt)
            lam = (t + dt) / step.time
        stab = _stabilisation_at(c, progress, lam)
        anchor = u if c.viscous else start_u
        forces = previous.forces + lam * (target.forces - previous.forces)
        prescribed = begin_presc + lam * (target.prescribed - begin_presc)
        start = guess
        if start is None and dt_done > 0.0 and t < step.time * (1 - 1e-12):
            # Newton starts from the last increment's displacement extrapolated
            # (Abaqus's EXTRAPOLATION=LINEAR): on the wrist the first correction
            # from the converged state, on a tangent whose contact and ligaments
            # are about to change, raised the residual 5000 times
            start = u + (dt / dt_done) * (u - u_last)
        try:
            u_new, its, residual, states_new, extras, work = solve_increment(
                c, progress, u, forces, prescribed, target.mask, stab, anchor, states, dt, start
            )
        except (Diverged, SolverError) as why:
            progress.increments.append(Increment(step.name, t + dt, dt, MAX_ITERATIONS, False))
            dt_done = 0.0  # the retry starts from the converged state
            retry = t >= step.time * (1 - 1e-12)
            if retry:  # settling: the dampers were cut too far
                failures += 1
                progress.stab_scale *= cut
                settling_step = _settling_step(settling_step, 0.5)
                progress.say(
                    f"step {step.name!r}: settling increment at t = {t:.4g} s failed ({why}); "
                    "the dampers restored, to be cut by less"
                )
                if failures >= MAX_SETTLING_FAILURES:
                    carried = _stab_load(c, progress, u, u_last, forces)
                    message = (
                        f"settling at the full load failed {failures} times in a row ({why}), "
                        f"the stabilisation still carrying {100 * carried:.2f}% of the load"
                    )
                    raise _stopped(
                        c, progress, u, states, f"step {step.name!r}: {message}"
                    ) from None
                continue
            progress.say(
                f"step {step.name!r}: increment to t = {t + dt:.4g} s failed ({why}); cutting back"
            )
            if isinstance(why, Inverted):
                inversion = f"; to t = {t + dt:.6g} s {why}"
            dt *= 0.25
            if dt < step.minimum_increment * (1 - 1e-9):
                # what turned inside out on the way down is the likelier cause, where the
                # smallest increment ended otherwise
                earlier = "" if isinstance(why, Inverted) else inversion
                raise _stopped(
                    c,
                    progress,
                    u,
                    states,
                    f"step {step.name!r}: the increment to t = {t + 4 * dt:.6g} s did not "
                    f"converge even at the minimum increment {step.minimum_increment:g} s "
                    f"({why}{earlier}); the last converged state is at t = {t:.6g} s",
                ) from None
            continue
        share = _stab_share(c, u_new, anchor, stab, progress.solid_energy + work)
        if not c.viscous and share > energy_bound and progress.stab_scale > WEAKEST_STABILISATION:
            # too strong: weaken the stabilisation and solve the increment again,
            # from where it converged
            progress.stab_scale = max(
                WEAKEST_STABILISATION,
                progress.stab_scale * max(0.02, 0.5 * energy_bound / share),
            )
            progress.say(
                f"step {step.name!r}: stabilisation energy {100 * share:.1f}% of strain "
                f"energy is above the bound; stabilisation scaled to "
                f"{progress.stab_scale:.3g} of its initial stiffness, increment solved again"
            )
            guess = u_new
            continue
        guess = None
        retry, failures, inversion = False, 0, ""
        progress.solid_energy += work
        progress.internal = extras["internal"]
        u_last, u, states = u, u_new, states_new
        dt_done = dt
        t = min(t + dt, step.time)
        count += 1
        progress.increments.append(Increment(step.name, t, dt, its, True, residual))
        progress.max_share = max(progress.max_share, share)
        progress.say(
            f"step {step.name!r} increment {count}: t = {t:.4g} s (dt {dt:.3g}), "
            f"{its} iterations, residual {residual:.2e} N"
            + (f", stabilisation energy {100 * share:.2f}% of strain energy" if stab > 0 else "")
        )
        if count >= step.max_increments and t < step.time * (1 - 1e-12):
            raise SolverError(
                f"step {step.name!r}: {count} increments reached only t = {t:.4g} of "
                f"{step.time:g} s"
            )
        if its <= 5:
            dt *= 1.5
        if settling:
            growth = 2.0 if its <= EASY_SETTLING else 0.5 if its > 2 * EASY_SETTLING else 1.0
            settling_step = _settling_step(settling_step, growth)
    return u, states


def _retry_cut(cut: float) -> float:
    """What a settling increment that failed after dividing the dampers by `cut` divides
    them by when solved again: the square root of it, or half of it where that is less
    (under 4; below 2 the dampers are made stiffer than before the failed increment, the
    bodies let move less): on the coarse healthy wrist a settling increment that left the
    dampers as they were failed, and solved again as it was it would fail again."""
    return cut**0.5 if cut >= 4.0 else cut / 2.0


def _stalled(carried: list[float]) -> bool:
    """Whether settling has stalled: the dampers' share of the load, `carried` at the
    start of each settling increment after a converged one, above `STALLED_SHARE` and not
    halved over the last `SETTLING_PATIENCE` of them."""
    return (
        len(carried) > SETTLING_PATIENCE
        and carried[-1] > STALLED_SHARE
        and carried[-1] > 0.5 * carried[-1 - SETTLING_PATIENCE]
    )


def _settling_step(step_mm: float, factor: float) -> float:
    """Return the settling step, mm, `step_mm` times `factor` within `SETTLING_STEP_RANGE`."""
    low, high = SETTLING_STEP_RANGE
    return float(np.clip(step_mm * factor, low, high))


def _increment_size(step, t: float, dt: float) -> float:
    """Return the next increment of `step` at time `t` (s) after one of `dt`: at most the
    step's maximum, and the step's end in one increment rather than a sliver after it."""
    dt = min(dt, step.maximum_increment)
    remaining = step.time - t
    if remaining < (1 + SLIVER) * dt and remaining <= step.maximum_increment:
        dt = remaining  # also whenever less than dt is left
    return dt


def _stabilisation_at(c: CompiledModel, progress: Progress, lam: float) -> float:
    """Return the stabilisation's stiffness, as a share of its initial one, at the share
    `lam` of the step's load: the model's own (viscous) kept to the end, the solver's
    ramped off."""
    if not c.stab_nodes.any():
        return 0.0
    if c.viscous:
        return progress.stab_scale
    return progress.stab_scale * max(0.0, 1.0 - lam)


def _stopped(c: CompiledModel, progress: Progress, u, states, message: str) -> SolverError:
    """Return the `SolverError` that stops the solve: `message` and what may be free,
    with the last converged state (`u`, contact `states`) as its ``last_converged``."""
    error = SolverError(message + _free_hint(c, u))
    error.last_converged = _solution(c, progress, u, states)
    return error


def _free_hint(c: CompiledModel, u: np.ndarray) -> str:
    norm = np.linalg.norm(u, axis=1)
    held = holding(c.model)
    hint = ""
    if np.isfinite(norm).all() and norm.max() > 0:
        body = held.bodies[int(held.node_body[int(np.argmax(norm))])]
        hint = f"; the largest displacement is in {brief(body)}, which may be free to move"
    if held.conditional:
        hint += (
            f" (bodies {listing(held.conditional)} are held only by contact or one-way "
            "springs, which must hold them at the end of the step, when the stabilisation "
            "is gone)"
        )
    return hint


def _stab_load(
    c: CompiledModel, progress: Progress, u: np.ndarray, u_last: np.ndarray, forces: np.ndarray
) -> float:
    """The net force the viscous stabilisation exerts on the bodies it holds at `u`
    (from `u_last`, the increment before), summed in magnitude over the bodies, as a
    share of the applied load `forces` (summed in magnitude over the nodes): what the
    bodies' supports would have to carry without it."""
    f = progress.stab_scale * c.stab_stiffness[:, None] * (u - u_last)
    net = sum(float(np.linalg.norm(f[nodes].sum(axis=0))) for nodes in c.stab_groups)
    load = max(float(np.linalg.norm(forces, axis=1).sum()), 1e-12)
    return net / load


def _settling_cut(moved_mm: float, step_mm: float) -> float:
    """What the next settling increment divides the dampers by, after the held bodies
    moved at most `moved_mm` in the last: `step_mm` over that, within 1 and
    `SETTLING_CUT`."""
    return float(np.clip(step_mm / max(moved_mm, 1e-12), 1.0, SETTLING_CUT))


def _settled(
    c: CompiledModel, progress: Progress, u: np.ndarray, u_last: np.ndarray, forces: np.ndarray
) -> bool:
    return _stab_load(c, progress, u, u_last, forces) <= SETTLED


def _stab_share(
    c: CompiledModel, u: np.ndarray, anchor: np.ndarray, stab: float, strain: float
) -> float:
    """The stabilisation springs' energy as a share of the strain energy `strain`."""
    if stab <= 0:
        return 0.0
    energy = 0.5 * stab * float(np.sum(c.stab_stiffness[:, None] * (u - anchor) ** 2))
    return energy / max(strain, 1e-300)


def _solution(c: CompiledModel, progress: Progress, u, states) -> Solution:
    model = c.model
    # reactions: what the supports add so that the nodes are in equilibrium
    target = c.loading(model.steps[-1], progress.say)
    residual, _, extras = system(c, progress, u, target.forces, 0.0, u, states, tangent=False)
    reaction_forces = np.zeros((model.n_nodes, 3))
    # the reduced residual is along each node's own axes: back to global ones
    local = c.reduce(residual).reshape(-1, 3)
    reaction_forces[c.retained] = np.einsum("nji,nj->ni", c.frames[c.retained], local)
    reaction_forces = held_part(model, reaction_forces)
    stresses = c.assembler.stresses(u)
    voigt = [s[..., [0, 1, 2, 0, 1, 2], [0, 1, 2, 1, 2, 0]] for s in stresses]
    nodal = np.zeros((model.n_nodes, 6))
    count = np.zeros(model.n_nodes)
    for block, s in zip(c.blocks, voigt, strict=True):
        at_nodes = np.einsum("nq,mqc->mnc", block.shape.extrapolation, s)
        np.add.at(nodal, block.connectivity.ravel(), at_nodes.reshape(-1, 6))
        np.add.at(count, block.connectivity.ravel(), 1.0)
    nodal /= np.maximum(count, 1)[:, None]
    spring_forces, connector_forces = {}, {}
    for name, axial in extras["springs"].items():
        (connector_forces if name in c.connector_names else spring_forces)[name] = axial
    contact = {}
    for pair, ev in zip(c.contacts, extras["contact"], strict=True):
        touching = ev.pressure > 0
        contact[pair.name] = ContactResult(
            force=ev.total,
            normal_force=ev.normal,
            area=float(pair.area[touching].sum()),
            peak_pressure=float(ev.pressure.max(initial=0.0)),
        )
    solve_time = sum(r.seconds for r in progress.solve_records)
    diagnostics = {
        "strain_energy": progress.solid_energy,
        "stabilisation_energy_share": progress.max_share,
        "newton_iterations": float(sum(i.iterations for i in progress.increments if i.converged)),
        "linear_solves": float(len(progress.solve_records)),
        "linear_solve_seconds": solve_time,
        **{f"{k.replace(' ', '_')}_seconds": v for k, v in progress.timer.seconds.items()},
    }
    progress.say(
        "time: "
        + ", ".join(f"{k} {v:.2f} s" for k, v in progress.timer.seconds.items())
        + f"; {len(progress.solve_records)} linear solves"
    )
    return Solution(
        solver=NAME,
        version=__version__,
        displacement=u,
        stress=tuple(voigt),
        nodal_stress=nodal,
        reaction_forces=reaction_forces,
        spring_forces=spring_forces,
        connector_forces=connector_forces,
        contact=contact,
        reactions=boundary_reactions(model, reaction_forces),
        increments=tuple(progress.increments),
        log=tuple(progress.log),
        diagnostics=diagnostics,
    )


def solve(
    model: FEModel,
    linear_solver: str = "auto",
    stabilisation: float = STABILISATION,
    energy_bound: float = ENERGY_BOUND,
    *,
    registry: Registry | None = None,
) -> Solution:
    """Solve `model` (mm, N, MPa, s) with the embedded solver; return its `Solution`.

    linear_solver : ``auto`` (by size and what is installed) or ``pardiso``, ``cholmod``,
        ``splu``, ``amg-cg``
    stabilisation : soft-spring stiffness for bodies held only by contact and one-way
        springs, as a fraction of their mean diagonal stiffness (0 turns it off, and such a
        body is then an error)
    energy_bound : the largest stabilisation energy share of the strain energy accepted
        without a warning in the log
    registry : where the materials' models are looked up and their constants checked
        (`vsurgery.fe.materials.material_models`; None: the core's own models)
    Raises `SolverError` when a body is free, an increment fails at the minimum size (its
    ``last_converged`` attribute holds the last converged state as a `Solution`) or a
    material's model is not linear-elastic or neo-Hookean, the two it implements.
    """
    materials.material_models(model, registry)
    progress = Progress(internal=np.zeros((model.n_nodes, 3)))
    compiled = compile_model(model, linear_solver, stabilisation, progress)
    return run_steps(compiled, progress, energy_bound)
