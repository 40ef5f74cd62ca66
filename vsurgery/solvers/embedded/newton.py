"""One increment of the embedded solver: Newton-Raphson with a line search over a
`CompiledModel`.

`system` evaluates the residual and the tangent at a displacement; `solve_increment`
iterates from a converged state to the next, and converges when both

- the force residual at the free degrees of freedom is at most the step's force tolerance
  times the largest of the applied forces, reactions and internal forces, and
- the energy of the residual along the last correction is at most `ENERGY_TOLERANCE` times
  that of the first correction of the increment, or of the work of the elastic forces over
  the increment where that is larger (see `vsurgery.solvers.embedded.solver`), or the last
  correction is under `DISPLACEMENT_TOLERANCE` of the increment;

or when the force residual is down to rounding (`ROUNDING`). An increment that cannot
converge raises `Diverged`, which the increment control answers by cutting it back.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from vsurgery.solvers.embedded import contact as contact_mod
from vsurgery.solvers.embedded.compiled import CompiledModel, Progress

ENERGY_TOLERANCE = 1e-8
#: ... or, the force residual within its tolerance, the last correction below this share of
#: the increment's largest displacement (Abaqus's C_n): in the wrist's closed joints a few
#: contact points at zero gap switch on and off from one iterate to the next, and Newton
#: went round a cycle of three iterates, all within the force tolerance, without meeting
#: the energy criterion.
DISPLACEMENT_TOLERANCE = 1e-2
#: The relative residual a Newton correction is solved to by an iterative linear solver
#: (an inexact Newton method; Eisenstat & Walker, SIAM J. Sci. Comput. 17, 1996). What is
#: left is the next iteration's to remove, and a thousandfold fall is more than a Newton
#: iteration in the wrist's joints gives (3 to 50 times, as contact points switch):
#: solving further only costs Krylov iterations. On the coarse healthy wrist, GMRES on the
#: kept factorisation reached a tenth of the force tolerance (relative residuals of 2e-5
#: to 1e-3) in 6 to 64 iterations, and an increment's first correction, at 1e-8, in 55 to
#: more than 80, where a fresh factorisation costs as much as about 60
#: (docs/embedded-solver.md).
LINEAR_RTOL = 1e-3
#: After this many iterations the force tolerance is widened by `LATE_FORCE_FACTOR`, as
#: CalculiX and Abaqus do (*CONTROLS: R_p = 0.02 in place of R_n = 0.005 after I_P = 9
#: iterations): in closed joints the contact points at the rim keep switching, and the
#: residual hovers at one to four times the tolerance without settling below it.
LATE_ITERATIONS = 9
LATE_FORCE_FACTOR = 4.0
#: A residual below this times the largest diagonal stiffness (N/mm) times the largest
#: displacement (mm) is rounding (about 5000 machine epsilons of the element forces that
#: cancel in it): the increment has converged whatever the tolerances above say.
ROUNDING = 1e-12
MAX_ITERATIONS = 25
#: An increment whose force residual is still above `STAGNATION_FACTOR` times its (widened)
#: tolerance after `STAGNATION_ITERATIONS` iterations is cut back rather than iterated to
#: `MAX_ITERATIONS`: on the coarse wrist a settling increment that converged in 18
#: iterations was at 2.3 times its tolerance after 12, and one at 27 times went on for 13
#: more (5 minutes) before an element turned inside out.
STAGNATION_ITERATIONS = 12
STAGNATION_FACTOR = 10.0


class Diverged(Exception):
    """An increment that must be cut back, and why."""


class Inverted(Diverged):
    """An increment that turned an element inside out (its message names the element)."""


def system(
    c: CompiledModel,
    progress: Progress,
    u: np.ndarray,
    forces: np.ndarray,
    stab: float,
    anchor: np.ndarray,
    states,
    tangent: bool = True,
):
    """Return (residual (n, 3), N; tangent or None; extras) at displacements `u`, with the
    stabilisation at `stab` times its stiffness, springs to `anchor` (n, 3)."""
    t0 = time.perf_counter()
    x = c.nodes + u
    K_lin = c.assembler.matrix(c.linear_data)
    internal = (K_lin @ u.ravel()).reshape(-1, 3)
    f_nl, data_nl, j_min = c.assembler.nonlinear(u, tangent)
    if j_min <= 0:
        raise Inverted(f"{c.assembler.inverted} turned inside out (J <= 0)")
    internal += f_nl
    progress.timer.add("assembly", t0)
    residual = internal - forces
    rows, cols, blocks = [], [], []
    extras = {"springs": {}, "contact": []}
    if c.springs is not None:
        f_s, tangent_s, axial = c.springs.evaluate(x, u, tangent)
        residual -= f_s
        extras["springs"] = axial
        if tangent_s is not None:
            rows.append(tangent_s[0])
            cols.append(tangent_s[1])
            blocks.append(tangent_s[2])
    t1 = time.perf_counter()
    for pair, state in zip(c.contacts, states, strict=True):
        ev = pair.evaluate(x, u, state, c.symmetric)
        residual -= ev.force
        extras["contact"].append(ev)
        extras.setdefault("contact_stiffness", []).append(ev.stiffness)
    progress.timer.add("contact", t1)
    # the elastic forces of solids, springs and contact (their work is the strain energy)
    extras["internal"] = residual + forces
    if stab > 0:
        k = stab * c.stab_stiffness
        residual += k[:, None] * (u - anchor)
    if not tangent:
        return residual, None, extras
    t0 = time.perf_counter()
    data = c.linear_data + data_nl if data_nl is not None else c.linear_data
    if stab > 0:
        data = data.copy() if data is c.linear_data else data
        data[c.diagonal] += (stab * c.stab_stiffness)[:, None, None] * np.eye(3)
    K = c.assembler.matrix(data)
    extra = [ks for ks in extras.pop("contact_stiffness", []) if ks.nnz]
    if rows:
        extra.append(_block_matrix(*map(np.concatenate, (rows, cols, blocks)), len(u)))
    if extra:
        K = K + sum(extra[1:], extra[0]).tobsr(blocksize=(3, 3))
    progress.timer.add("assembly", t0)
    return residual, K, extras


def solve_increment(
    c: CompiledModel,
    progress: Progress,
    u0,
    forces,
    prescribed,
    mask,
    stab,
    anchor,
    states,
    dt,
    guess=None,
):
    """Solve the increment from the converged state `u0` (Newton starts at `guess`
    when given); return (u, iterations, residual, contact states, extras, work of the
    elastic forces over the increment)."""
    fixed = mask[c.retained].ravel()
    free = ~fixed
    tolerance = progress.force_tolerance
    args = (forces, stab, anchor, states)
    u, evaluated, predicted = _start(c, progress, u0, guess, args)
    residual, tangent, extras = evaluated
    prescribed_q = prescribed[c.retained].ravel()
    first_energy = None
    last_dq = None
    rounding = 0.0  # N, the residual that rounding alone leaves (set with the tangent)
    allowed = tolerance
    for iteration in range(1, MAX_ITERATIONS + 1):
        R = c.reduce(residual)
        # the force scale: the largest applied, reaction or internal force now, or the
        # mean of those of the converged increments so far where that is larger (a
        # state that is free of stress, like a rigid motion, has none of its own)
        scale_force = max(
            np.abs(c.reduce(forces)).max(initial=0.0),
            np.abs(R[fixed]).max(initial=0.0),
            np.abs(c.reduce(extras["internal"])).max(initial=0.0),
            float(np.mean(progress.force_scales)) if progress.force_scales else 0.0,
            1e-12,
        )
        force_error = np.abs(R[free]).max(initial=0.0)
        if not np.isfinite(force_error):
            raise Diverged("the residual is not finite")
        if iteration > 1:
            energy = abs(float(last_dq[free] @ R[free]))
            # strain energy by the trapezoidal rule on the solids' internal forces
            work = 0.5 * float(np.sum((u - u0) * (progress.internal + extras["internal"])))
            moved = float(np.abs(u - u0).max(initial=0.0))
            correction = np.abs(last_dq[free]).max(initial=0.0) / max(moved, 1e-300)
            allowed = tolerance * (LATE_FORCE_FACTOR if iteration > LATE_ITERATIONS else 1.0)
            if force_error <= rounding or (
                force_error <= allowed * scale_force
                and (
                    energy <= ENERGY_TOLERANCE * max(first_energy, abs(work))
                    or correction <= DISPLACEMENT_TOLERANCE
                )
            ):
                new_states = [contact_mod.ContactState(ev.slip) for ev in extras["contact"]]
                progress.force_scales.append(scale_force)
                return u, iteration - 1, force_error, new_states, extras, work
            if force_error > 1e6 * scale_force:
                raise Diverged(f"the residual grew to {force_error:.3g} N")
            if (
                iteration > STAGNATION_ITERATIONS
                and force_error > STAGNATION_FACTOR * allowed * scale_force
            ):
                raise Diverged(
                    f"the residual is still {force_error:.3g} N, "
                    f"{force_error / (allowed * scale_force):.0f} times its tolerance, after "
                    f"{iteration - 1} iterations (largest in {c.part_at(_worst(c, R, free))})"
                )
        t0 = time.perf_counter()  # the linear system is assembly too
        K = c.reduce_matrix(tangent)
        tangent = None  # only the reduced system is needed from here
        # the prescribed part of the correction: all of it on the first, none after
        step_presc = np.where(fixed, prescribed_q - c.local(u)[c.retained].ravel(), 0.0)
        # a body moved rigidly by its supports before it touches anything has no force
        # to scale the tolerance by: its residual is the rounding of forces of the size
        # stiffness x displacement, which no correction lowers
        rounding = (
            ROUNDING
            * np.abs(K.diagonal()).max(initial=0.0)
            * max(np.abs(u).max(initial=0.0), np.abs(step_presc).max(initial=0.0))
        )
        b = -(R + K @ step_presc)
        A, b = _apply_dirichlet(K, b, fixed, step_presc)
        progress.timer.add("assembly", t0)
        t0 = time.perf_counter()
        # CG starts the first correction from the previous increment's, scaled to this
        # increment's size; each correction only needs to reduce the residual (inexact
        # Newton): convergence is judged on the exact residual all the same
        guess = None
        if iteration == 1 and not predicted and progress.first_correction is not None:
            previous_dq, previous_dt = progress.first_correction
            guess = previous_dq * (dt / previous_dt) if len(previous_dq) == len(b) else None
        # CG may stop at negative curvature (a tangent made indefinite by a large trial
        # step): its iterate still lowers the energy, and the line search takes it on
        dq, record = c.linear.solve(
            A,
            b,
            c.symmetric,
            x0=guess,
            rtol=LINEAR_RTOL,
            truncate=True,
        )
        dq[fixed] = step_presc[fixed]  # exactly, whatever the iterative solve reached
        if iteration == 1:
            progress.first_correction = (dq, dt)
        progress.timer.add("linear solves", t0)
        progress.solve_records.append(record)
        worst = _worst(c, R, free)
        progress.say(
            f"  iteration {iteration}: force residual {force_error:.3e} N "
            f"(tolerance {allowed * scale_force:.1e} N, largest in {c.part_at(worst)})"
            + (
                f", last correction {correction:.1e} of the increment (largest in "
                f"{c.part_at(np.abs(c.expand(last_dq)).max(axis=1).argmax())})"
                if iteration > 1
                else ""
            )
            + f"; {record}"
        )
        if first_energy is None:  # the work of the first correction, loads and supports
            first_energy = max(abs(float(dq[free] @ b[free])), 1e-300)
        # line search on the residual energy along dq (Crisfield): s(a) = dq . R(u + a dq)
        # over the free unknowns, the prescribed ones moved in full whatever a. Its value
        # at a = 0 is that with the prescribed step taken, the linearised residual
        # -b: on an increment's first correction R alone is the converged state's
        # rounding noise, whose sign would let the search cut the free unknowns while
        # the prescribed ones move, crushing the elements next to them
        share = _touch_share(c, u, dq, fixed)
        if share < 1.0:  # a body free but for contact: to its first touch (FIRST_TOUCH)
            dq = np.where(fixed, dq, share * dq)
            progress.say(f"    contact: step {share:.2g} of the correction, to the first touch")
        s0 = -float(dq[free] @ b[free])
        del K, A  # the next tangent is built below: do not hold two at a time
        alpha, u, residual, tangent, extras = line_search(c, progress, u, dq, fixed, s0, args)
        if alpha < 1.0:
            progress.say(f"    line search: step {alpha:.2f} of the correction")
        last_dq = dq * alpha
    raise Diverged(f"no convergence in {MAX_ITERATIONS} iterations")


def _worst(c: CompiledModel, R: np.ndarray, free: np.ndarray) -> int:
    """Return the node with the largest force residual `R` (reduced) at the `free` unknowns."""
    return int(np.abs(c.expand(np.where(free, R, 0.0))).max(axis=1).argmax())


def _start(c: CompiledModel, progress: Progress, u0, guess, args):
    """Return (u, `system` at u, whether u is the predicted `guess`): Newton starts at
    `guess` unless there is none or it turns an element inside out (an extrapolated
    start that crushes a cartilage wedge says nothing about the increment, which may
    still converge from the converged state `u0`)."""
    if guess is not None:
        try:
            return guess.copy(), system(c, progress, guess, *args), True
        except Diverged as why:
            progress.say(f"  start: from the converged state; the predicted one fails ({why})")
    return u0.copy(), system(c, progress, u0, *args), False


def _touch_share(c: CompiledModel, u: np.ndarray, dq: np.ndarray, fixed: np.ndarray) -> float:
    """The share of correction `dq` (the prescribed unknowns moved in full) that no
    contact pair's open slave point overcloses the master by more than its first touch
    allows (`PenaltyContact.touch_share`), from displacements `u`."""
    if not c.contacts:
        return 1.0
    x = c.nodes + u
    free_part = c.expand(np.where(fixed, 0.0, dq))
    fixed_part = c.expand(np.where(fixed, dq, 0.0))
    share = 1.0
    for pair in c.contacts:
        # the prescribed part is taken in full, so only the free part can be cut
        moved = x + fixed_part
        share = min(share, pair.touch_share(moved, free_part))
    return share


def line_search(c: CompiledModel, progress: Progress, u, dq, fixed, s0, system_args):
    """Return (alpha, u, residual, tangent, extras) at u + alpha dq, the prescribed
    unknowns moved in full whatever alpha.

    alpha brackets the root of s(a) = dq . R(u + a dq) over the free unknowns
    (Crisfield, Non-linear Finite Element Analysis of Solids and Structures, vol. 1,
    9.3) by regula falsi with the Illinois modification, between 0.1 and 1, until
    |s| <= 0.8 |s0|; a full step that is still downhill is taken as it is. A trial that
    turns an element inside out counts as overshooting: the step is halved (down to
    0.1, then the increment fails). Without a bracket, the secant alone swung between
    two trial steps on a contact pair whose active set changed, and kept the last."""
    free = ~fixed

    def trial(alpha):
        step = dq * alpha
        step[fixed] = dq[fixed]
        u_trial = u + c.expand(step)
        try:
            evaluated = system(c, progress, u_trial, *system_args)
        except Diverged:
            return np.inf, None
        return float(dq[free] @ c.reduce(evaluated[0])[free]), (u_trial, *evaluated)

    s_high, state = trial(1.0)
    if state is not None and (s0 >= 0 or s_high <= 0 or abs(s_high) <= 0.8 * abs(s0)):
        return (1.0, *state)
    if s0 >= 0:
        raise Inverted(f"{c.assembler.inverted} turned inside out (J <= 0)")
    low, s_low, high = 0.0, s0, 1.0
    kept = (abs(s_high), 1.0, state) if state is not None else None
    while high - low > 1e-3 and high > 0.1 + 1e-9:
        if np.isfinite(s_high):
            alpha = low - s_low * (high - low) / (s_high - s_low)
        else:
            alpha = 0.5 * (low + high)
        width = high - low
        alpha = min(max(alpha, 0.1, low + 0.1 * width), high - 0.1 * width)
        s_alpha, state = trial(alpha)
        if state is not None and (kept is None or abs(s_alpha) < kept[0]):
            kept = (abs(s_alpha), alpha, state)
        if state is not None and abs(s_alpha) <= 0.8 * abs(s0):
            break
        if s_alpha < 0:
            low, s_low = alpha, s_alpha
            s_high *= 0.5  # Illinois: an end kept twice in a row counts for less
        else:
            high, s_high = alpha, s_alpha
            s_low *= 0.5
    if kept is None:
        raise Inverted(
            f"{c.assembler.inverted} turned inside out (J <= 0) even at a tenth of the step"
        )
    return (kept[1], *kept[2])


def _block_matrix(rows: np.ndarray, cols: np.ndarray, blocks: np.ndarray, n: int) -> sp.bsr_matrix:
    """Sum 3 x 3 `blocks` (m, 3, 3) at node pairs (`rows`, `cols`) into a (3 n, 3 n) BSR
    matrix."""
    i = (3 * rows[:, None, None] + np.arange(3)[None, :, None]).repeat(3, axis=2)
    j = (3 * cols[:, None, None] + np.arange(3)[None, None, :]).repeat(3, axis=1)
    matrix = sp.coo_matrix((blocks.ravel(), (i.ravel(), j.ravel())), shape=(3 * n, 3 * n))
    return matrix.tobsr(blocksize=(3, 3))


def _apply_dirichlet(K: sp.bsr_matrix, b: np.ndarray, fixed: np.ndarray, values: np.ndarray):
    """Return (K', b') with the `fixed` unknowns' rows and columns replaced by a scaled
    identity and b' holding their `values` times that scale, keeping K' symmetric. `K` is
    a BSR matrix of 3 x 3 blocks with every diagonal block present; it is not changed."""
    if not fixed.any():
        return K, b
    scale = float(np.abs(K.diagonal()).mean())
    keep = (~fixed).astype(float).reshape(-1, 3)
    block_row = np.repeat(np.arange(len(K.indptr) - 1), np.diff(K.indptr))
    data = K.data * keep[block_row][:, :, None]
    data *= keep[K.indices][:, None, :]
    diagonal = np.flatnonzero(block_row == K.indices)
    b = b * keep.ravel() + scale * values * fixed
    if len(diagonal) == len(keep):
        diagonal = diagonal[np.argsort(block_row[diagonal])]
        data[diagonal] += scale * (1.0 - keep)[:, :, None] * np.eye(3)
        return sp.bsr_matrix((data, K.indices, K.indptr), shape=K.shape), b
    # a sum of sparse matrices may drop all-zero diagonal blocks (nodes in no element)
    A = sp.bsr_matrix((data, K.indices, K.indptr), shape=K.shape) + sp.diags(scale * fixed)
    return A.tobsr(blocksize=(3, 3)), b
