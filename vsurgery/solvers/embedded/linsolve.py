"""Solve the sparse stiffness systems through the best solver present.

Direct solvers where the factors fit in memory, smoothed-aggregation AMG with conjugate
gradients beyond:

- ``pardiso``: Intel MKL PARDISO through pypardiso, used only if already installed (MKL's
  licence is proprietary: an optional extra, never a dependency);
- ``cholmod``: CHOLMOD through scikit-sparse, only if installed (its supernodal part is GPL);
- ``splu``: SciPy's SuperLU, always present, on the unknowns ordered by METIS's nested
  dissection of the nodes' graph (pymetis; `nested_dissection`), with the diagonal as
  pivots (`SPLU_OPTIONS`; the stiffness matrix is symmetric, and positive definite where it
  is held). On the wrist's tangents (quadratic tets and wedges, one thread) it factorised
  the coarse healthy wrist's (135 564 DOF) in 4.9 and 5.8 s and the dorsal construct's with
  its bones at 3.3 mm (362 004 DOF) in 29.1 and 26.4 s, plus 1 to 3 s for the ordering,
  where SuperLU's own minimum degree on K + K^T took 6.1, 9.3, 40.3 and 43.9 s to as many
  entries (65 to 80 M, 250 to 260 M), and its default column ordering with partial
  pivoting 860 s at 213 000 DOF. A factorisation is kept and preconditions CG (`gmres`
  for an unsymmetric tangent) on the next Newton iterations' matrices, and is renewed
  only when that needs more than `REUSE_ITERATIONS` iterations;
- ``amg-cg``: pyamg smoothed aggregation on 3 x 3 blocks with the six rigid-body modes as
  near-nullspace, as a preconditioner of CG (GMRES when the matrix is not symmetric). The
  preconditioner is kept across Newton iterations and rebuilt only when CG needs clearly
  more iterations than it did with a fresh one; the caller may pass a first guess (the
  nonlinear solver passes the previous increment's first correction).

Stiffness contrasts of 1e5 (titanium against cartilage) are handled by the strength of
connection: couplings weaker than `STRENGTH_THETA` sqrt(|a_ii a_jj|) are dropped before
aggregation, so that no aggregate straddles a stiff and a soft part. Measured on a titanium
block with a 1 mm layer 1e5 times softer (37 000 DOF, quadratic tets): 175 CG iterations
with every coupling kept, 33 with theta = 0.02, the same as without the soft layer.

`LinearSolver.solve` returns the solution and a `SolveRecord` (method, seconds, iterations,
relative residual) that the nonlinear solver writes to its log.
"""

from __future__ import annotations

import importlib.util
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from vsurgery.errors import SolverError

#: Largest system (DOF) each direct solver is chosen for; beyond, AMG-CG.
DIRECT_LIMITS = {"pardiso": 400_000, "cholmod": 300_000, "splu": 400_000}

#: SuperLU's options for stiffness matrices ordered by `nested_dissection` (see the module
#: docstring): that order kept, and pivots taken on the diagonal unless one is below this
#: share of its column's largest entry (0: always the diagonal, for symmetric matrices).
SPLU_OPTIONS = {"permc_spec": "NATURAL", "options": {"SymmetricMode": True}}
UNSYMMETRIC_PIVOT_THRESHOLD = 0.01

#: The most Krylov iterations preconditioned by a kept factorisation before it is renewed
#: (on the coarse wrist a GMRES iteration on the factors cost 0.12 s, a factorisation 5 to
#: 9 s).
REUSE_ITERATIONS = 60
#: A kept factorisation that needed more Krylov iterations than this is renewed at the
#: next solve, before it fails.
REFRESH_ITERATIONS = 40

#: A relative residual above this (or ten times what was asked) after a solve means the
#: matrix is singular.
SINGULAR_RESIDUAL = 1e-4

#: The most Krylov iterations of one solve with a fresh AMG hierarchy, and how often GMRES
#: restarts there.
MAX_ITERATIONS = 2000
AMG_RESTART = 100

#: Strength-of-connection threshold of the AMG aggregation (see the module docstring).
STRENGTH_THETA = 0.02


@dataclass(frozen=True)
class SolveRecord:
    """What one linear solve did: `method`, wall `seconds` (`setup_seconds` of them to
    factorise or build the AMG hierarchy), CG `iterations` (0 for direct solvers) and the
    relative residual |b - K x| / |b| reached; `truncated` when CG stopped at a direction of
    negative curvature (`LinearSolver.solve`, ``truncate``)."""

    method: str
    n_dof: int
    seconds: float
    setup_seconds: float
    iterations: int
    residual: float
    truncated: bool = False

    def __str__(self) -> str:
        its = f", {self.iterations} iterations" if self.iterations else ""
        cut = ", stopped at negative curvature" if self.truncated else ""
        return (
            f"{self.method}: {self.n_dof} DOF in {self.seconds:.2f} s "
            f"(setup {self.setup_seconds:.2f} s{its}{cut}, residual {self.residual:.1e})"
        )


def available_methods() -> list[str]:
    """Return the linear solvers importable here, best first."""
    present = [
        name
        for name, module in (("pardiso", "pypardiso"), ("cholmod", "sksparse"))
        if importlib.util.find_spec(module) is not None
    ]
    return [*present, "splu", "amg-cg"]


def choose_method(n_dof: int, methods: list[str] | None = None) -> str:
    """Return the linear solver for a system of `n_dof` unknowns: the first direct solver
    present whose size limit it is within, else AMG-CG."""
    for method in methods or available_methods():
        if method == "amg-cg" or n_dof <= DIRECT_LIMITS[method]:
            return method
    return "amg-cg"


def nested_dissection(K: sp.spmatrix) -> np.ndarray:
    """Return a fill-reducing order of the unknowns of `K` (3 n, 3 n): METIS's nested
    dissection of the graph of the nodes that `K` couples, each node's three unknowns kept
    together. ``K[order][:, order]`` is the matrix to factorise."""
    import pymetis

    csr = K.tocsr()
    n = csr.shape[0] // 3
    rows = np.repeat(np.arange(csr.shape[0]) // 3, np.diff(csr.indptr))
    graph = sp.csr_matrix((np.ones(len(rows), np.int8), (rows, csr.indices // 3)), shape=(n, n))
    graph = (graph + graph.T).tocsr()  # METIS wants the graph symmetric, without loops
    graph.setdiag(0)
    graph.eliminate_zeros()
    graph.sort_indices()
    adjacency = pymetis.CSRAdjacency(adj_starts=graph.indptr, adjacent=graph.indices)
    perm, _ = pymetis.nested_dissection(adjacency=adjacency)
    return (3 * np.asarray(perm, dtype=np.int64)[:, None] + np.arange(3)).ravel()


class _OrderedFactors:
    """SuperLU's factors of a stiffness matrix with its unknowns in `nested_dissection`'s
    order; `solve` takes and returns vectors in the matrix's own order."""

    def __init__(self, K: sp.spmatrix, threshold: float) -> None:
        csr = K.tocsr()  # the tangent comes as 3 x 3 blocks: converted once, not twice
        self.order = nested_dissection(csr)
        self.shape = K.shape
        self.lu = spla.splu(
            csr[self.order][:, self.order].tocsc(), diag_pivot_thresh=threshold, **SPLU_OPTIONS
        )

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.empty_like(b)
        x[self.order] = self.lu.solve(b[self.order])
        return x


def rigid_body_modes(points: np.ndarray) -> np.ndarray:
    """Return the six rigid-body modes (3 n, 6) of nodes at `points` (n, 3), mm: three
    translations and three rotations about the centroid, interleaved x, y, z per node."""
    x = points - points.mean(axis=0)
    n = len(points)
    B = np.zeros((n, 3, 6))
    B[:, 0, 0] = B[:, 1, 1] = B[:, 2, 2] = 1.0
    scale = max(float(np.abs(x).max()), 1e-12)
    x = x / scale
    B[:, 1, 3], B[:, 2, 3] = -x[:, 2], x[:, 1]
    B[:, 0, 4], B[:, 2, 4] = x[:, 2], -x[:, 0]
    B[:, 0, 5], B[:, 1, 5] = -x[:, 1], x[:, 0]
    return B.reshape(3 * n, 6)


class LinearSolver:
    """Solve K x = b for a sequence of related stiffness matrices (one per Newton iteration).

    `method` is ``auto`` or one of `available_methods()`; `points` (n, 3), mm, are the node
    coordinates of the unknowns (for the AMG near-nullspace); `rtol` the relative residual
    CG must reach. `bodies` (n,) numbers the body each node belongs to (parts that only
    contact, springs or connectors join): AMG-CG then adds a coarse correction in the
    bodies' rigid motions to its preconditioner (`body_modes`); `frames` (n, 3, 3) the
    local axes (rows) of nodes whose unknowns are components along them.
    """

    def __init__(
        self,
        points: np.ndarray,
        method: str = "auto",
        rtol: float = 1e-8,
        bodies: np.ndarray | None = None,
        frames: np.ndarray | None = None,
    ) -> None:
        n_dof = 3 * len(points)
        methods = available_methods()
        if method == "auto":
            method = choose_method(n_dof, methods)
        elif method not in methods:
            raise SolverError(
                f"linear solver {method!r} is not available here; present: {methods}"
            )
        self.method = method
        self.points = points
        self.rtol = rtol
        self.modes = None if bodies is None else body_modes(points, bodies, frames)
        self._coarse = None
        self._hierarchy = None
        self._factor = None
        self._fresh_iterations = 0

    def solve(
        self,
        K: sp.spmatrix,
        b: np.ndarray,
        symmetric: bool = True,
        x0: np.ndarray | None = None,
        rtol: float | None = None,
        truncate: bool = False,
    ) -> tuple[np.ndarray, SolveRecord]:
        """Return (x, record) for the system K x = b; `K` is (3 n, 3 n), N/mm, `b` (3 n,).

        `x0` is a first guess for CG (a previous solution of a similar system); `rtol`
        overrides the relative residual CG must reach (an inexact Newton correction).
        An indefinite `K` (CG meets p . K p <= 0) is a `SolverError`, unless `truncate`:
        CG then returns the iterate it reached, which lowers the energy whose Hessian K
        is (Newton-CG's truncation, Nocedal & Wright, Numerical Optimization, 7.1), and
        the record says so; direct solvers solve indefinite systems as they are."""
        start = time.perf_counter()
        norm_b = float(np.linalg.norm(b))
        if norm_b == 0:
            x = np.zeros_like(b)
            return x, SolveRecord(self.method, len(b), 0.0, 0.0, 0, 0.0)
        setup = 0.0
        iterations = 0
        truncated = False
        if self.method == "amg-cg":
            x, setup, iterations, truncated = self._amg(
                K, b, symmetric, x0, rtol or self.rtol, truncate
            )
        elif self.method == "splu":
            x, setup, iterations = self._splu(K, b, symmetric, x0, rtol or self.rtol)
        else:
            t0 = time.perf_counter()
            x = self._direct(K, b)
            setup = time.perf_counter() - t0
        if not np.all(np.isfinite(x)):
            raise SolverError(
                f"the {self.method} linear solve gave non-finite values: the stiffness matrix is "
                "singular (a part is free to move, or a material constant is zero)"
            )
        residual = float(np.linalg.norm(b - K @ x)) / norm_b
        # a factorisation that "succeeded" on a singular matrix leaves far more than asked
        if residual > max(SINGULAR_RESIDUAL, 10.0 * (rtol or self.rtol)) and not truncated:
            raise SolverError(
                f"the {self.method} linear solve left a relative residual of {residual:.1e}: "
                "the stiffness matrix is singular (a part is free to move)"
            )
        record = SolveRecord(
            self.method,
            len(b),
            time.perf_counter() - start,
            setup,
            iterations,
            residual,
            truncated,
        )
        return x, record

    def _direct(self, K: sp.spmatrix, b: np.ndarray) -> np.ndarray:
        if self.method == "pardiso":
            import pypardiso

            return pypardiso.spsolve(K.tocsr(), b)
        if self.method == "cholmod":
            from sksparse.cholmod import CholmodNotPositiveDefiniteError, cholesky

            try:
                return cholesky(K.tocsc())(b)
            except CholmodNotPositiveDefiniteError as exc:
                raise SolverError(f"the stiffness matrix is not positive definite: {exc}") from exc
        raise AssertionError(f"no direct solve for {self.method!r}")

    def _splu(
        self, K: sp.spmatrix, b: np.ndarray, symmetric: bool, x0, rtol: float
    ) -> tuple[np.ndarray, float, int]:
        """Return (x, factorisation seconds, Krylov iterations) by SuperLU: the kept
        factorisation as a preconditioner if it still converges within `REUSE_ITERATIONS`,
        else a fresh one."""
        if self._factor is not None and self._factor.shape == K.shape:
            M = spla.LinearOperator(K.shape, matvec=self._factor.solve, dtype=float)
            if symmetric:
                x, iterations, status = conjugate_gradients(K, b, M, x0, rtol, REUSE_ITERATIONS)
            else:
                x, iterations, status = gmres(
                    K, b, M, x0, rtol, REUSE_ITERATIONS, REUSE_ITERATIONS
                )
            if status == CONVERGED:
                if iterations > REFRESH_ITERATIONS:  # drifting: the next solve factorises
                    self._factor = None
                return x, 0.0, iterations
        import warnings

        t0 = time.perf_counter()
        self._factor = None  # free the old factors before making new ones
        threshold = 0.0 if symmetric else UNSYMMETRIC_PIVOT_THRESHOLD
        with warnings.catch_warnings():
            warnings.simplefilter("error", spla.MatrixRankWarning)
            try:
                self._factor = _OrderedFactors(K, threshold)
            except (RuntimeError, spla.MatrixRankWarning) as exc:
                raise SolverError(f"the stiffness matrix is singular ({exc})") from exc
        return self._factor.solve(b), time.perf_counter() - t0, 0

    def _amg(
        self, K: sp.spmatrix, b: np.ndarray, symmetric: bool, x0, rtol: float, truncate: bool
    ) -> tuple[np.ndarray, float, int, bool]:
        if np.any(K.diagonal() <= 0):
            raise SolverError(
                "the stiffness matrix has a zero or negative diagonal entry: a node carries "
                "no stiffness (an unconnected node, or a part with no elements)"
            )
        A = (
            K
            if sp.isspmatrix_bsr(K) and K.blocksize == (3, 3)
            else sp.bsr_matrix(K, blocksize=(3, 3))
        )
        if not A.data.flags.c_contiguous:  # else every product copies the matrix
            A = sp.bsr_matrix((np.ascontiguousarray(A.data), A.indices, A.indptr), shape=A.shape)
        setup = 0.0
        if self._hierarchy is None:
            setup = self._build(A)
        # a reused hierarchy gets a budget: past it the matrix has moved too far from the
        # one the hierarchy was built on, and a fresh one is cheaper than more iterations
        budget = (
            MAX_ITERATIONS
            if setup
            else max(2 * self._fresh_iterations, self._fresh_iterations + 20)
        )
        x, iterations, status = self._krylov(A, b, x0, symmetric, rtol, budget)
        if status == BUDGET and not setup:
            setup = self._build(A)
            x, iterations, status = self._krylov(A, b, x0, symmetric, rtol, MAX_ITERATIONS)
        if status == NEGATIVE_CURVATURE and not truncate:
            raise SolverError(
                f"the stiffness matrix is not positive definite (CG met a direction of "
                f"negative curvature at iteration {iterations}): a tangent past a limit point, "
                "elements close to turning inside out, or a part free to move"
            )
        if status == BUDGET:
            raise SolverError(
                f"AMG-preconditioned {'CG' if symmetric else 'GMRES'} did not converge in "
                f"{iterations} iterations: the stiffness matrix is singular or nearly so (a "
                "free part, or a tangent close to buckling)"
            )
        if setup and status == CONVERGED:
            self._fresh_iterations = iterations
        return x, setup, iterations, status == NEGATIVE_CURVATURE

    def _build(self, A: sp.bsr_matrix) -> float:
        import pyamg

        t0 = time.perf_counter()
        if self.modes is not None:
            # the bodies' rigid motions, solved exactly: Z (Z^T A Z)^-1 Z^T
            coarse = (self.modes.T @ (A @ self.modes)).toarray()
            coarse = 0.5 * (coarse + coarse.T)
            self._coarse = np.linalg.pinv(coarse, rcond=1e-12, hermitian=True)
        self._hierarchy = pyamg.smoothed_aggregation_solver(
            A,
            B=rigid_body_modes(self.points),
            strength=("symmetric", {"theta": STRENGTH_THETA}),
            # a forward sweep before and a backward one after keep the V-cycle symmetric
            # (as CG needs) at half the cost of symmetric sweeps on both sides: 2.8 s
            # against 3.9 s a CG iteration at 1.5 M DOF, for a few more iterations
            presmoother=("gauss_seidel", {"sweep": "forward"}),
            postsmoother=("gauss_seidel", {"sweep": "backward"}),
            # the rigid-body modes are the exact near-nullspace: smoothing them first
            # (pyamg's default) cost 4x the setup here and saved no CG iteration
            improve_candidates=None,
            # the prolongator smoothed with the inverse 3 x 3 diagonal blocks: 10% fewer CG
            # iterations than with the scalar diagonal, at the same setup cost
            smooth=("jacobi", {"omega": 4.0 / 3.0, "weighting": "block"}),
            max_coarse=1000,  # blocks (of 3, then 6 unknowns): a cheap coarse factorisation
            coarse_solver="splu",
        )
        return time.perf_counter() - t0

    def _krylov(
        self, A: sp.bsr_matrix, rhs: np.ndarray, x0, symmetric: bool, rtol: float, budget: int
    ) -> tuple[np.ndarray, int, str]:
        """Return (x, iterations, status) of `conjugate_gradients` (GMRES where `A` is
        not symmetric)."""
        M = self._hierarchy.aspreconditioner(cycle="V")
        if self._coarse is not None:
            M = self._with_bodies(M)
        if symmetric:
            return conjugate_gradients(A, rhs, M, x0, rtol, budget)
        return gmres(A, rhs, M, x0, rtol, budget, AMG_RESTART)

    def _with_bodies(self, amg) -> spla.LinearOperator:
        """Return the preconditioner `amg` plus the coarse correction in the bodies' rigid
        motions (additive, so still symmetric: CG takes it)."""
        Z, E = self.modes, self._coarse

        def apply(r: np.ndarray) -> np.ndarray:
            r = np.ravel(r)
            return amg @ r + Z @ (E @ (Z.T @ r))

        return spla.LinearOperator(amg.shape, matvec=apply, dtype=float)


def body_modes(
    points: np.ndarray, bodies: np.ndarray, frames: np.ndarray | None = None
) -> sp.csr_matrix:
    """Return Z (3 n, 6 b): the six rigid-body modes of each of the b bodies that `bodies`
    (n,) numbers 0 .. b-1, over nodes at `points` (n, 3), mm, zero off the body; unknowns
    along local axes where `frames` (n, 3, 3) gives them.

    A model of bones that only cartilage contact and ligament springs join has, besides
    the stiff deformations of each bone, the soft motions of the bones against each other:
    near-rigid, and out of reach of AMG's local smoothing once its aggregates straddle
    bones. Solved exactly in the preconditioner, they no longer hold CG back."""
    n = len(points)
    rows, cols, values = [], [], []
    for body in np.unique(bodies):
        nodes = np.flatnonzero(bodies == body)
        modes = rigid_body_modes(points[nodes]).reshape(len(nodes), 3, 6)
        if frames is not None:
            modes = np.einsum("nij,njk->nik", frames[nodes], modes)
        dof = (3 * nodes[:, None] + np.arange(3)).ravel()
        rows.append(np.repeat(dof, 6))
        cols.append(np.tile(6 * body + np.arange(6), len(dof)))
        values.append(modes.reshape(-1))
    n_bodies = int(bodies.max()) + 1
    return sp.csr_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
        shape=(3 * n, 6 * n_bodies),
    )


#: How `conjugate_gradients` ended.
CONVERGED, BUDGET, NEGATIVE_CURVATURE = "converged", "budget", "negative curvature"


def conjugate_gradients(
    A: sp.spmatrix, b: np.ndarray, M, x0: np.ndarray | None, rtol: float, budget: int
) -> tuple[np.ndarray, int, str]:
    """Solve A x = b by CG preconditioned by `M` to |b - A x| <= `rtol` |b|; return (x,
    iterations, status): `CONVERGED`, `BUDGET` (`budget` iterations did not reach it) or
    `NEGATIVE_CURVATURE` (x is the iterate before the first direction p with p . A p <= 0).

    Unlike SciPy's `cg`, CG stops at negative curvature: it proves `A` indefinite (a
    tangent past a limit point, an element about to turn inside out), where CG would spend
    its whole budget (2000 iterations, minutes, on the first Newton correction of too large
    an increment of a neo-Hookean cube).
    """
    x = np.zeros_like(b) if x0 is None else np.array(x0, dtype=float)
    r = b - A @ x if x0 is not None else b.copy()
    goal = rtol * float(np.linalg.norm(b))
    if float(np.linalg.norm(r)) <= goal:
        return x, 0, CONVERGED
    z = M @ r
    rz = float(r @ z)
    p = z.copy()
    for iteration in range(1, budget + 1):
        Ap = A @ p
        curvature = float(p @ Ap)
        if curvature <= 0:
            # on the first direction the iterate has not moved: step along the
            # preconditioned residual, still downhill
            return (x + z if iteration == 1 else x), iteration, NEGATIVE_CURVATURE
        step = rz / curvature
        x += step * p
        r -= step * Ap
        if float(np.linalg.norm(r)) <= goal:
            return x, iteration, CONVERGED
        z = M @ r
        rz_next = float(r @ z)
        p *= rz_next / rz
        p += z
        rz = rz_next
    return x, budget, BUDGET


def gmres(
    A: sp.spmatrix,
    b: np.ndarray,
    M,
    x0: np.ndarray | None,
    rtol: float,
    budget: int,
    restart: int,
) -> tuple[np.ndarray, int, str]:
    """Solve A x = b by GMRES right-preconditioned by `M` (Saad, Iterative Methods for
    Sparse Linear Systems, 2nd ed., algorithm 9.5), restarted every `restart` iterations,
    to |b - A x| <= `rtol` |b|; return (x, iterations, status): `CONVERGED` or `BUDGET`
    (`budget` iterations did not reach it).

    Preconditioned on the right, GMRES minimises the true residual over x0 + M K_j(A M), so
    the residual it watches is the one asked for. SciPy's `gmres` preconditions on the
    left and watches |M (b - A x)|: with the factors of an older matrix as M (a kept
    factorisation) that met its goal on the wrist's tangents while |b - A x| was 49
    times too large, and the solve was counted a failure.
    """
    x = np.zeros_like(b) if x0 is None else np.array(x0, dtype=float)
    goal = rtol * float(np.linalg.norm(b))
    r = b - A @ x if x0 is not None else b.copy()
    beta = float(np.linalg.norm(r))
    iterations = 0
    while beta > goal:
        if iterations >= budget:
            return x, iterations, BUDGET
        m = min(restart, budget - iterations)
        V = np.zeros((m + 1, len(b)))  # orthonormal basis of the Krylov space of A M
        H = np.zeros((m + 1, m))  # the Hessenberg matrix, turned triangular by rotations
        rotations = np.zeros((m, 2))
        g = np.zeros(m + 1)  # the rotated right-hand side beta e_1; |g[j + 1]| = |r_j|
        V[0] = r / beta
        g[0] = beta
        for j in range(m):
            w = A @ (M @ V[j])
            for _ in range(2):  # classical Gram-Schmidt, twice (as good as modified)
                h = V[: j + 1] @ w
                w -= h @ V[: j + 1]
                H[: j + 1, j] += h
            H[j + 1, j] = float(np.linalg.norm(w))
            if H[j + 1, j] > 0:
                V[j + 1] = w / H[j + 1, j]
            for i, (c, s) in enumerate(rotations[:j]):
                H[i, j], H[i + 1, j] = c * H[i, j] + s * H[i + 1, j], c * H[i + 1, j] - s * H[i, j]
            norm = float(np.hypot(H[j, j], H[j + 1, j]))
            if norm == 0:  # A M is singular on the Krylov space: no iterate gets closer
                return x, iterations, BUDGET
            c, s = H[j, j] / norm, H[j + 1, j] / norm
            rotations[j] = c, s
            H[j, j], H[j + 1, j] = norm, 0.0
            g[j], g[j + 1] = c * g[j], -s * g[j]
            iterations += 1
            if abs(g[j + 1]) <= goal:  # also where A M V[j] lay in the basis (H[j + 1, j] = 0)
                break
        k = j + 1
        y = sla.solve_triangular(H[:k, :k], g[:k])
        x += M @ (y @ V[:k])  # M applied once more rather than M V kept: half the memory
        r = b - A @ x  # the true residual, free of the recurrence's rounding
        beta = float(np.linalg.norm(r))
    return x, iterations, CONVERGED
