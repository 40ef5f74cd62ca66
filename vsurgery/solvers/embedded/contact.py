"""Penalty contact with regularised Coulomb friction between element surfaces.

Point-to-surface: every Gauss point of the slave surface's faces is checked against the
faces of the master surface, which are split into flat triangles through their corner and
mid-side nodes, with a normal field made continuous across them. The search is vectorised:
a KD-tree over the triangles' centroids in the current configuration gives a few
candidates per point, and the closest point on each candidate is computed for all points
at once. Each point carries its Gauss weight of the slave area, so the penalty acts as a
pressure and the slave face's nodes are loaded as the element's own shape functions say:

- normal: p = k_n max(0, -g), MPa, with g the signed gap along the master's outward normal
  (k_n in MPa/mm, the interaction's stiffness);
- friction: the tangential relative displacement loads a stick spring of k_t MPa/mm; when
  its traction passes mu p the node slips (return mapping) and the slip is kept at the end
  of each converged increment.

The tangent is not symmetric: sliding friction grows with the pressure, and the gap,
measured along the continuous normal rather than the face's own, changes as a point slides
over a face (`MasterSurface.slope`). For a solver that needs a symmetric matrix
(Cholesky) both are left out of the tangent, not out of the residual.

The solver moves slave nodes onto the master before it starts (`compiled.compile_model`, as
``ADJUST`` does: within a pair's adjust distance or overclosed, or those of its node set to
adjust); what gap or overclosure is left at the Gauss points of a slave face whose nodes
were all moved (between them, on a curved master) is taken as touching, without moving
anything more; a face only partly moved keeps its gaps. A pair's clearance (``*CLEARANCE``)
sets the initial gap of every slave point facing the master instead, moving nothing.
Either way a point that starts touching is checked through a contact point that moves with
it, put on the master at the start (offset along the master's normal by the gap it is
taken not to have).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

# Flat sub-triangles of each face type, as face-local node indices (corners, then
# mid-sides of consecutive corners): tri6 into 4, quad4 into 2, quad8 into 6.
_SPLIT = {
    3: ((0, 1, 2),),
    6: ((0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5)),
    4: ((0, 1, 2), (0, 2, 3)),
    8: ((0, 4, 7), (1, 5, 4), (2, 6, 5), (3, 7, 6), (4, 5, 6), (4, 6, 7)),
}

#: Candidate triangles examined per slave node.
CANDIDATES = 8


def _triangle_rule_6() -> tuple[np.ndarray, np.ndarray]:
    """Dunavant's 6-point rule on the unit triangle (degree 4)."""
    a, b = 0.445948490915965, 0.091576213509771
    wa, wb = 0.223381589678011 / 2, 0.109951743655322 / 2
    points = [[a, a], [1 - 2 * a, a], [a, 1 - 2 * a], [b, b], [1 - 2 * b, b], [b, 1 - 2 * b]]
    return np.hstack([np.array(points), np.zeros((6, 1))]), np.array([wa] * 3 + [wb] * 3)


def _split_in_four(rule: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The rule applied on each of the four triangles of the unit triangle's midpoint split."""
    points, weights = rule
    corners = np.array(
        [[[0, 0], [0.5, 0], [0, 0.5]], [[0.5, 0], [1, 0], [0.5, 0.5]],
         [[0, 0.5], [0.5, 0.5], [0, 1]], [[0.5, 0.5], [0, 0.5], [0.5, 0]]]
    )  # fmt: skip
    r, s = points[:, :1], points[:, 1:2]
    mapped = [a + (b - a) * r + (c - a) * s for a, b, c in corners]
    flat = np.concatenate(mapped)
    return np.hstack([flat, np.zeros((len(flat), 1))]), np.tile(weights / 4, 4)


#: Contact points of quadratic triangular faces: Dunavant's 6-point rule on each quarter of
#: the face (24). On a 2 x 2 mesh of 0.5 mm cartilage layers the joint force moved from
#: 5.21 N (6 points) to 5.29 N (24), against 5.35 N from ccx's face-to-face contact: fewer
#: points let a soft quadratic face sink between them.
CONTACT_RULES = {6: _split_in_four(_triangle_rule_6())}

#: Gap (mm) up to which a slave point counts as touching.
TOUCHING = 1e-9

#: Passes that move the points a pair starts touching (strain-free or at a clearance)
#: out onto their master again where, moved along their first normal, they found another
#: closest point still inside it.
CLOSING_PASSES = 3

#: How far (a share of the master's longest edge) a Newton correction may carry a slave
#: point that is open into the master before it is cut back to there
#: (`PenaltyContact.touch_share`).
FIRST_TOUCH = 1e-3


def nearest_on_triangles(points: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (closest point (m, 3), barycentric weights (m, 3)) on triangles `tri`
    (m, 3, 3) of `points` (m, 3): the projection when it falls inside, else the nearest
    point of the three edges."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    e1, e2 = b - a, c - a
    d = points - a
    g11, g12, g22 = (np.einsum("ij,ij->i", p, q) for p, q in ((e1, e1), (e1, e2), (e2, e2)))
    r1, r2 = np.einsum("ij,ij->i", d, e1), np.einsum("ij,ij->i", d, e2)
    det = np.maximum(g11 * g22 - g12 * g12, 1e-300)
    s = (g22 * r1 - g12 * r2) / det
    t = (g11 * r2 - g12 * r1) / det
    w = np.stack([1 - s - t, s, t], axis=1)
    outside = (w < 0).any(axis=1)
    if outside.any():
        best = np.full(outside.sum(), np.inf)
        wo = np.zeros((outside.sum(), 3))
        p = points[outside]
        for i, j in ((0, 1), (1, 2), (2, 0)):
            pi, pj = tri[outside, i], tri[outside, j]
            edge = pj - pi
            f = np.clip(
                np.einsum("ij,ij->i", p - pi, edge)
                / np.maximum(np.einsum("ij,ij->i", edge, edge), 1e-300),
                0,
                1,
            )
            dist = np.linalg.norm(pi + f[:, None] * edge - p, axis=1)
            better = dist < best
            best[better] = dist[better]
            wo[better] = 0
            wo[better, i] = 1 - f[better]
            wo[better, j] = f[better]
        w[outside] = wo
    return np.einsum("mk,mki->mi", w, tri), w


#: A slave point is beside the master (not in contact) when its offset from its closest
#: master point leans further from the normal than this (tan 45 deg): at the master's rim.
#: Its contact fades out on the way there (`project`'s reach).
BESIDE = 1.0
#: ... by more than this share of the search radius (two edges): a point on the surface,
#: which an adjust or a closed contact puts there, is never beside it.
RIM_TOLERANCE = 0.02


def project(points: np.ndarray, x: np.ndarray, triangles: np.ndarray, radius: float):
    """Return, for each of `points` (m, 3), the closest triangle of `triangles` (t, 3) at
    node coordinates `x` (index (m,), -1 where none lies within `radius` mm of its
    centroid's neighbourhood), the barycentric weights (m, 3), the signed distance along
    the surface's normal there (m,), mm, that unit normal (m, 3), outward by the
    triangles' orientation and continuous from one triangle to the next, and the share of
    its contact the point keeps (m,), 1 over the surface.

    A point whose closest master point lies off to its side (`BESIDE`) has none (-1).
    Beyond the master's rim, where its closest point is on the rim's edge, its contact
    fades out linearly with its offset to the side, from `RIM_TOLERANCE` to there: cut off
    at once, a point pressed 0.3 mm into the wrist's scaphotrapezoid cartilage at its rim
    was in contact at 14 MPa in one Newton iterate and beside it in the next, and Newton
    cycled between the two (at 60% of the grip load)."""
    m = len(points)
    tri_x = x[triangles]
    tree = cKDTree(tri_x.mean(axis=1))
    k = min(CANDIDATES, len(triangles))
    dist, cand = tree.query(points, k=k, distance_upper_bound=radius)
    dist, cand = dist.reshape(m, k), cand.reshape(m, k)
    valid = np.isfinite(dist)
    cand = np.where(valid, cand, 0)
    flat = cand.ravel()
    q, w = nearest_on_triangles(np.repeat(points, k, axis=0), tri_x[flat])
    gap = np.linalg.norm(q - np.repeat(points, k, axis=0), axis=1).reshape(m, k)
    gap = np.where(valid, gap, np.inf)
    choice = np.argmin(gap, axis=1)
    rows = np.arange(m)
    found = np.isfinite(gap[rows, choice])
    best = cand[rows, choice]
    weights = w.reshape(m, k, 3)[rows, choice]
    closest = q.reshape(m, k, 3)[rows, choice]
    # the normal field is made continuous across the facets: the facets' area-weighted
    # normals averaged at their nodes, interpolated at the closest point (a faceted normal
    # jumps from one facet to the next, and a node sliding over an edge stalls Newton)
    facet = np.cross(tri_x[:, 1] - tri_x[:, 0], tri_x[:, 2] - tri_x[:, 0])
    at_nodes = np.zeros_like(x)
    np.add.at(at_nodes, triangles.ravel(), np.repeat(facet, 3, axis=0))
    normal = np.einsum("mk,mki->mi", weights, at_nodes[triangles[best]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
    offset = points - closest
    signed = np.einsum("ij,ij->i", offset, normal)
    # A point beside the master surface rather than above or below it (its closest point
    # is on the surface's rim, off to one side): no contact, or a slave layer wider than
    # its master would be "inside" it all along the master's edge.
    lateral = np.linalg.norm(offset - signed[:, None] * normal, axis=1)
    depth = BESIDE * np.abs(signed)
    reach = np.clip(
        (depth + RIM_TOLERANCE * radius - lateral) / np.maximum(depth, 1e-300), 0.0, 1.0
    )
    return np.where(found & (reach > 0), best, -1), weights, signed, normal, reach


@dataclass
class ContactState:
    """What a contact pair carries from one converged increment to the next: the plastic
    slip of each slave point (m, 3), mm."""

    slip: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class ContactEvaluation:
    """One evaluation of a contact pair at given displacements.

    force : (n, 3), N, contact forces acting on the nodes (slave and master)
    stiffness : (3 n, 3 n) tangent (-d force / du), N/mm
    pressure : (m,) MPa, normal pressure at each slave point; slip : (m, 3) the plastic slip
    to keep if the increment converges
    total : (3,) N, force on the slave surface; normal : N, magnitude of its normal part
    """

    force: np.ndarray = field(repr=False)
    stiffness: sp.csr_matrix = field(repr=False)
    pressure: np.ndarray = field(repr=False)
    slip: np.ndarray = field(repr=False)
    total: np.ndarray = field(repr=False)
    normal: float = 0.0


def contact_points(faces: dict[int, np.ndarray], nodes: np.ndarray):
    """Return the Gauss points of slave faces grouped by node count ({6: (f, 6), ...}):
    (face nodes (m, W), shape-function values (m, W), area (m,), mm^2), padded to the
    largest face (W nodes) with weight 0. The area is the point's Gauss weight times the
    face's area element in the reference configuration."""
    from vsurgery.solvers.embedded.shape import FACE_SHAPES, SHAPES

    width = max(faces)
    point_nodes, values, areas = [], [], []
    for k, f in sorted(faces.items()):
        shape = SHAPES[FACE_SHAPES[k]]
        points, rule = CONTACT_RULES.get(k, (shape.points, shape.weights))
        N = shape.values(points)  # (q, k)
        dN = shape.gradients(points)  # (q, k, 2)
        tangents = np.einsum("fki,qkj->fqij", nodes[f], dN)
        area = np.linalg.norm(np.cross(tangents[..., 0], tangents[..., 1]), axis=-1)
        q = len(rule)
        ids = np.zeros((len(f), q, width), dtype=np.int64)
        ids[:, :, :k] = f[:, None, :]
        weights = np.zeros((len(f), q, width))
        weights[:, :, :k] = N
        point_nodes.append(ids.reshape(-1, width))
        values.append(weights.reshape(-1, width))
        areas.append((area * rule).ravel())
    return np.concatenate(point_nodes), np.concatenate(values), np.concatenate(areas)


class PenaltyContact:
    """A slave surface pressed against a master surface through a penalty interaction.

    The slave side is sampled at the Gauss points of its faces (a point-to-surface
    formulation: on quadratic faces, a node-to-surface one loads corner and mid-side nodes
    unlike the element does, and the corners lift off); each point carries its share of the
    slave area. `slave_faces`, `master_faces` as `FEModel.surface_faces` gives them;
    `nodes` (n, 3), mm; `stiffness` k_n and `stick_stiffness` k_t in
    MPa/mm; `friction` mu; `adjust` mm, the pair's adjust distance (the search reaches
    that much further); `clearance` mm, the gap each slave point facing the master starts
    with (None: its geometric one); `moved` (n,) bool, the nodes the solver moved onto the
    master (``ADJUST``), whose faces' points start touching (None: no node was moved);
    `table` the interaction's (overclosure mm, pressure MPa) points in place of the linear
    penalty (`Interaction.pressure_table`); `strain_free`: points that start inside the
    master start touching it, unloaded (`ContactPair.overclosure`).
    """

    def __init__(
        self,
        name: str,
        slave_faces: dict[int, np.ndarray],
        master_faces: dict[int, np.ndarray],
        nodes: np.ndarray,
        stiffness: float,
        friction: float,
        stick_stiffness: float,
        adjust: float,
        clearance: float | None = None,
        moved: np.ndarray | None = None,
        table: tuple[tuple[float, float], ...] | None = None,
        strain_free: bool = False,
    ) -> None:
        self.name = name
        self.table = None if table is None else np.array(table, dtype=float).T
        self.surface = MasterSurface(master_faces)
        self.master = master_triangles = self.surface.triangles
        self.point_nodes, self.point_values, self.area = contact_points(slave_faces, nodes)
        self.kn, self.kt, self.mu = stiffness, stick_stiffness, friction
        a, b, c = (nodes[master_triangles[:, k]] for k in range(3))
        edge = max(np.linalg.norm(b - a, axis=1).max(), np.linalg.norm(c - a, axis=1).max())
        self.adjust = adjust
        self.radius = 2.0 * edge + adjust
        # Each point's contact point sits at `shift` from it, moving with it: on the master
        # where the point starts touching (on a face whose nodes were all adjusted, or
        # facing the master with a clearance of 0), so that the gap is measured from there
        # and its tangent, which leaves out terms of the order of the gap, stays exact.
        self.shift = np.zeros((len(self.area), 3))
        tri0, _, _, _, gap0, normal0, _ = self._gaps(nodes)
        if clearance is not None:
            closed = np.where(tri0 >= 0, gap0 - clearance, 0.0)
        elif moved is not None:
            # a point of a face only partly adjusted keeps its gap: its unmoved nodes do
            on_moved = moved[self.point_nodes] | (self.point_values == 0)
            closed = np.where((tri0 >= 0) & on_moved.all(axis=1), gap0, 0.0)
        elif strain_free:  # overclosed points start touching, unloaded
            closed = np.where(tri0 >= 0, np.minimum(gap0, 0.0), 0.0)
        else:
            closed = np.zeros(len(self.area))
        self.shift = -closed[:, None] * normal0
        # a point moved out along its normal may find another closest point, still inside:
        # over the dorsal plate's 1.1 mm overlap with a coarse hamate, one pass left 15 N
        # at rest (21 MPa at the deepest point) strain-free, and at a clearance of 0 the
        # plate's peak was 446 MPa at a tenth of the grip where ccx's was 25 MPa
        floor = clearance
        if floor is None and moved is None and strain_free:
            floor = 0.0
        if floor is not None:
            for _ in range(CLOSING_PASSES):
                tri1, _, _, _, gap1, normal1, _ = self._gaps(nodes)
                left = np.where(tri1 >= 0, np.minimum(gap1 - floor, 0.0), 0.0)
                self.shift -= left[:, None] * normal1
        self.adjusted = int(np.count_nonzero(closed))

    def __len__(self) -> int:
        return len(self.area)

    @property
    def master_triangles(self) -> int:
        """Number of flat triangles the master faces are split into."""
        return len(self.master)

    def initial_state(self) -> ContactState:
        """Return the state before the first increment: no slip."""
        return ContactState(slip=np.zeros((len(self.area), 3)))

    def _at_points(self, field: np.ndarray) -> np.ndarray:
        return np.einsum("mk,mki->mi", self.point_values, field[self.point_nodes])

    def _gaps(self, x: np.ndarray):
        """Return (triangle (m,), -1 where none is near; barycentric weights (m, 3) on it;
        master face nodes (m, W) and their shape-function values (m, W) at the projection;
        signed gap (m,), mm; unit normal (m, 3); the share of its area in contact (m,),
        less than 1 beyond the master's rim) of every slave point at coordinates `x`.

        The closest point is searched on the flat split of the master faces, but the gap is
        measured to the face's own interpolation there, through the same shape functions
        that carry the contact force to the face's nodes: measured to the flat triangle,
        its change with a node's motion is not the one the tangent assumes (on quadratic
        faces the normal tangent was 25% off a finite-difference one, and Newton converged
        linearly, stalling loaded cartilage layers)."""
        points = self._at_points(x) + self.shift
        tri, barycentric, _, normal, reach = project(points, x, self.master, self.radius)
        masters, values = self.surface.weights(np.maximum(tri, 0), barycentric)
        on_master = np.einsum("mk,mki->mi", values, x[masters])
        gap = np.einsum("mi,mi->m", points - on_master, normal)
        return tri, barycentric, masters, values, gap, normal, reach

    def _law(self, overclosure: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (pressure, MPa; its slope, MPa/mm) at each point's `overclosure` (mm):
        the linear penalty, or the table, linear between its points and constant outside
        them (the CalculiX manual, *SURFACE BEHAVIOR, TABULAR), nothing where open. A point
        that just touches takes the slope of the table's first segment, as it takes k_n."""
        if self.table is None:
            return np.maximum(self.kn * overclosure, 0.0), np.full_like(overclosure, self.kn)
        h, p = self.table
        pressure = np.where(overclosure > 0, np.interp(overclosure, h, p), 0.0)
        slopes = np.concatenate([np.diff(p) / np.diff(h), [0.0]])  # 0 past the last point
        segment = np.searchsorted(h, np.maximum(overclosure, h[0]), side="right") - 1
        return pressure, slopes[segment]

    def touch_share(self, x: np.ndarray, du: np.ndarray) -> float:
        """Return the share (0, 1] of the motion `du` (n, 3), mm, from coordinates `x`
        where the pair touches nowhere, up to which none of its slave points overcloses the
        master by more than `FIRST_TOUCH` of an element's edge (the gaps linearised along
        the master's normal); 1 where the pair already touches.

        A body that nothing holds but contact it has yet to make has only the solver's
        soft stabilisation to hold it: the first Newton correction of a punch under a
        force carried it hundreds of millimetres, through the block and past the reach of
        the contact search, so the contact never acted. Stopped at its first touch, the
        next correction finds the contact active and holding."""
        tri, _, masters, w, gap, normal, _ = self._gaps(x)
        if ((tri >= 0) & (gap <= TOUCHING)).any():
            return 1.0
        moving = self._at_points(du) - np.einsum("mk,mki->mi", w, du[masters])
        closing = np.einsum("mi,mi->m", moving, normal)  # mm, the change of each gap
        depth = FIRST_TOUCH * (self.radius - self.adjust) / 2.0
        open_ = (tri >= 0) & (gap > TOUCHING) & (gap + closing < -depth)
        if not open_.any():
            return 1.0
        return float(np.min((gap[open_] + depth) / -closing[open_]))

    def evaluate(
        self, x: np.ndarray, u: np.ndarray, state: ContactState, symmetric: bool = True
    ) -> ContactEvaluation:
        """Return the contact forces and tangent at current coordinates `x` and
        displacements `u` (n, 3), mm, from the slip kept in `state`.

        The tangent is the derivative of the forces but for terms of the order of the
        gap and of the pressure over the faces' size, and is not symmetric: the gap is
        measured along the continuous normal field, not the face's own normal, so a point
        sliding over the face changes its gap (`MasterSurface.slope`). `symmetric` leaves
        that and the coupling of sliding friction to the pressure out, for a solver that
        needs a symmetric matrix (on the wrist, a symmetrised slope term converged worse
        than none)."""
        tri, barycentric, masters, w, gap, n, reach = self._gaps(x)
        area = self.area * reach  # mm^2, what of each point's area is in contact
        gap = np.where(tri >= 0, gap, np.inf)
        # touching counts as contact, so that surfaces that start closed (adjusted) carry
        # stiffness from the first iteration
        active = gap <= TOUCHING
        law, k_n = self._law(np.where(active, -gap, 0.0))
        pressure = np.where(active, law, 0.0)
        # relative displacement of the slave point and its master point, tangential part
        rel = self._at_points(u) - np.einsum("mk,mki->mi", w, u[masters])
        P = np.eye(3) - np.einsum("mi,mj->mij", n, n)
        rel_t = np.einsum("mij,mj->mi", P, rel)
        elastic = rel_t - np.einsum("mij,mj->mi", P, state.slip)
        trial = self.kt * area[:, None] * elastic  # N
        limit = self.mu * pressure * area
        size = np.linalg.norm(trial, axis=1)
        held, d_size, d_limit = rounded_coulomb(size, limit)
        # held / trial: 1 sticking, also with no trial force yet (a fresh contact's point,
        # whose stick stiffness the tangent must still carry)
        scale = np.divide(held, size, out=np.ones_like(size), where=size > 0)
        traction = np.where(active[:, None], trial * scale[:, None], 0.0)
        # slip kept if this increment converges: where the point slides past the rounded
        # corner, the part of the relative motion that a stick force at the corner's end
        # would not carry, so that steady sliding starts each increment there and carries
        # the full Coulomb force; inside the corner none (kept as slip there, the next
        # increment would start below the limit and settle up to 5% under it); out of
        # contact, all of it
        keep = np.minimum(1.0, limit * (1.0 + STICK_SLIP_BAND) / np.maximum(size, 1e-300))
        new_slip = np.where(active[:, None], rel_t - elastic * keep[:, None], rel_t)
        normal_force = pressure * area  # N, on the slave, along +n
        on_slave = normal_force[:, None] * n - traction
        # node weights: the slave face's shape functions, minus the master face's
        c = np.hstack([self.point_values, -w])  # (m, slave face nodes + master face nodes)
        ids = np.hstack([self.point_nodes, masters])
        force = np.zeros_like(x)
        np.add.at(
            force,
            ids[active].ravel(),
            (c[active][:, :, None] * on_slave[active][:, None, :]).reshape(-1, 3),
        )
        # tangent: k_n A n n^T, plus k_t A (|T|/|trial| (P - t t^T) + d|T|/d|trial| t t^T),
        # which is k_t A P sticking and mu p/|trial| k_t A (P - t t^T) sliding
        t_hat = trial / np.maximum(size, 1e-300)[:, None]
        tt = np.einsum("mi,mj->mij", t_hat, t_hat)
        Kt = (self.kt * area)[:, None, None] * (
            scale[:, None, None] * (P - tt) + d_size[:, None, None] * tt
        )
        Kn = (k_n * area)[:, None, None] * np.einsum("mi,mj->mij", n, n)
        if not symmetric:  # sliding friction grows with the pressure: -mu k_n A t n^T
            coupling = (d_limit * self.mu * k_n * area)[:, None, None] * np.einsum(
                "mi,mj->mij", t_hat, n
            )
            Kt = Kt - coupling
        # tangent: sum over points of (c c^T) (x) K_p = C^T D C, with C the (points x nodes)
        # weights and D the points' 3 x 3 blocks: a sparse product, not m (W + 3)^2 blocks
        K = (Kn + Kt)[active]
        stiffness = _weighted_blocks(c[active], ids[active], K, len(x))
        if not symmetric and active.any():
            # the normal force's change with the slope: k_n A n (-b)^T against the
            # point's motion relative to the flat triangle under it
            under = np.maximum(tri[active], 0)
            slope = self.surface.slope(x, under, barycentric[active], n[active])
            relative = np.hstack([self.point_values[active], -barycentric[active]])
            relative_ids = np.hstack([self.point_nodes[active], self.surface.triangles[under]])
            blocks = -(k_n[active] * area[active])[:, None, None] * np.einsum(
                "mi,mj->mij", n[active], slope
            )
            stiffness = stiffness + _weighted_blocks(
                c[active], ids[active], blocks, len(x), relative, relative_ids
            )
        total = on_slave[active].sum(axis=0) if active.any() else np.zeros(3)
        normal_total = (normal_force[:, None] * n).sum(axis=0)
        return ContactEvaluation(
            force=force,
            stiffness=stiffness,
            pressure=pressure,
            slip=new_slip,
            total=total,
            normal=float(np.linalg.norm(normal_total)),
        )


#: Half-width, as a fraction of the Coulomb limit mu p A, of the rounding of the corner
#: between sticking and sliding (`rounded_coulomb`).
STICK_SLIP_BAND = 0.05


def rounded_coulomb(size: np.ndarray, limit: np.ndarray):
    """Return (friction force, N; its derivatives by `size` and by `limit`) of points whose
    trial stick force is `size` (N) against their Coulomb limit `limit` (N).

    The force is `size` sticking and `limit` sliding, with the corner between rounded over
    +-`STICK_SLIP_BAND` of the limit by a parabola tangent to both (below the sharp law by
    at most a quarter of that half-width, 1.25% of the limit, and only there; steady
    sliding starts each increment past the corner, `PenaltyContact.evaluate`, and carries
    the limit in full). At the sharp corner, points that slide in one Newton iterate stick
    in the next, hundreds at a time on a loaded cartilage layer, and the residual stalled
    at the size of one point's friction force."""
    low = limit * (1.0 - STICK_SLIP_BAND)
    x = size - low
    inside = (x > 0) & (size < limit * (1.0 + STICK_SLIP_BAND))
    sliding = ~inside & (x > 0)
    # r = x / (4 band limit): 0 .. 1/2 across the band
    r = np.divide(x, 4.0 * STICK_SLIP_BAND * limit, out=np.zeros_like(x), where=inside)
    force = np.where(inside, size - r * x, np.where(sliding, limit, size))
    d_size = np.where(inside, 1.0 - 2.0 * r, np.where(sliding, 0.0, 1.0))
    d_limit = np.where(
        inside,
        2.0 * r * (1.0 - STICK_SLIP_BAND) + 4.0 * STICK_SLIP_BAND * r**2,
        np.where(sliding, 1.0, 0.0),
    )
    return force, d_size, d_limit


def _weighted_blocks(
    c: np.ndarray,
    ids: np.ndarray,
    K: np.ndarray,
    n: int,
    c_right: np.ndarray | None = None,
    ids_right: np.ndarray | None = None,
) -> sp.csr_matrix:
    """Return sum_p (c_p c_p^T) (x) K_p as a (3 n, 3 n) matrix: points p with node weights
    `c` (m, w) on nodes `ids` (m, w) and 3 x 3 blocks `K` (m, 3, 3); with `c_right` and
    `ids_right`, sum_p (c_p c_right_p^T) (x) K_p (the columns' weights differ)."""
    m = len(K)
    D = sp.bsr_matrix((K, np.arange(m), np.arange(m + 1)), shape=(3 * m, 3 * m)).tocsr()
    left = _point_weights(c, ids, n)
    right = left if c_right is None else _point_weights(c_right, ids_right, n)
    return (left.T @ (D @ right)).tocsr()


def _point_weights(c: np.ndarray, ids: np.ndarray, n: int) -> sp.csr_matrix:
    """The (3 m, 3 n) matrix whose row 3 p + i holds c_pa at column 3 ids_pa + i."""
    m, w = c.shape
    rows = (3 * np.arange(m)[:, None, None] + np.arange(3)[None, None, :]).repeat(w, axis=1)
    cols = 3 * ids[:, :, None] + np.arange(3)[None, None, :]
    return sp.csr_matrix(
        (np.repeat(c[:, :, None], 3, axis=2).ravel(), (rows.ravel(), cols.ravel())),
        shape=(3 * m, 3 * n),
    )


class MasterSurface:
    """Master faces (grouped by node count, as `FEModel.surface_faces` gives them) split
    into flat triangles for the search, and the way back from a point on a triangle to the
    face's own shape functions, which carry the point's force to the face's nodes as the
    element expects (a flat split would put it on three of the six nodes of a quadratic
    face and dent a soft layer)."""

    def __init__(self, faces: dict[int, np.ndarray]) -> None:
        groups = sorted(faces.items())
        self.width = max(k for k, _ in groups)
        triangles, owner, local, padded = [], [], [], []
        offset = 0
        for k, f in groups:
            split = np.array(_SPLIT[k])
            triangles.append(f[:, split].reshape(-1, 3))
            owner.append(np.repeat(np.arange(len(f)) + offset, len(split)))
            local.append(np.tile(split, (len(f), 1)))
            rows = np.full((len(f), self.width), -1)
            rows[:, :k] = f
            padded.append(rows)
            offset += len(f)
        self.triangles = np.concatenate(triangles)
        self.owner = np.concatenate(owner)
        self.local = np.concatenate(local)
        self.faces = np.concatenate(padded)  # (faces, width), -1 where a face has fewer nodes
        self.face_size = (self.faces >= 0).sum(axis=1)

    def weights(self, tri: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (face nodes (m, width), shape-function values (m, width)) at the points
        with barycentric weights `w` (m, 3) on triangles `tri` (m,)."""
        from vsurgery.solvers.embedded.shape import FACE_SHAPES, SHAPES

        face = self.owner[tri]
        values = np.zeros((len(tri), self.width))
        for k in np.unique(self.face_size[face]):
            shape = SHAPES[FACE_SHAPES[k]]
            chosen = self.face_size[face] == k
            corners = shape.natural_nodes[self.local[tri[chosen]]]
            values[chosen, :k] = shape.values(np.einsum("mj,mjd->md", w[chosen], corners))
        return np.maximum(self.faces[face], 0), values

    def slope(self, x: np.ndarray, tri: np.ndarray, w: np.ndarray, normal: np.ndarray):
        """Return b (m, 3), mm/mm, the change of the gap of points that slide over the
        faces: d gap = -b . (dp - dq), dp a point's motion and dq that of the material
        point under it on its flat triangle `tri` (m,) (barycentric `w` (m, 3)), at node
        coordinates `x` (n, 3), mm.

        The gap is measured along `normal` (m, 3), the normal field made continuous over
        the facets (`project`), to the face's own interpolation: that normal is not the
        face's, so a point moving along the face by d xi (natural coordinates) changes its
        gap by (n . a) d xi, a = dx/dxi the face's tangents: left out, 70% of the gap's
        change went missing for points sliding over flat quadratic faces 23 deg apart,
        and Newton converged linearly on the wrist, its line search cutting most
        corrections to a quarter. d xi follows the point's projection on the flat
        triangle; b = 0 where the projection falls on the triangle's edge."""
        from vsurgery.solvers.embedded.shape import FACE_SHAPES, SHAPES

        face = self.owner[tri]
        b = np.zeros((len(tri), 3))
        corner = x[self.triangles[tri]]  # (m, 3, 3)
        P = np.stack([corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]], axis=2)
        inside = (w > 1e-9).all(axis=1)
        for k in np.unique(self.face_size[face]):
            chosen = (self.face_size[face] == k) & inside
            if not chosen.any():
                continue
            shape = SHAPES[FACE_SHAPES[k]]
            natural = shape.natural_nodes[self.local[tri[chosen]]][..., :2]  # (c, 3, 2)
            xi = np.einsum("mj,mjd->md", w[chosen], shape.natural_nodes[self.local[tri[chosen]]])
            tangents = np.einsum(
                "mki,mkd->mid", x[self.faces[face[chosen], :k]], shape.gradients(xi)
            )
            # xi = xi_0 + E (s, t), (s, t) = G^-1 P^T (p - q) on the flat triangle
            E = np.stack([natural[:, 1] - natural[:, 0], natural[:, 2] - natural[:, 0]], axis=2)
            along = np.einsum("mid,mi->md", tangents, normal[chosen])  # n . a
            v = np.einsum("mde,md->me", E, along)
            G = np.einsum("mji,mjk->mik", P[chosen], P[chosen])
            st = np.linalg.solve(G, v[..., None])[..., 0]
            b[chosen] = np.einsum("mie,me->mi", P[chosen], st)
        return b


def tie_weights(
    slave_nodes: np.ndarray,
    master_faces: dict[int, np.ndarray],
    nodes: np.ndarray,
    tolerance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (slave nodes (m,), master nodes (m, k), weights (m, k)) binding each of
    `slave_nodes` within `tolerance` mm of the master faces to the face's shape functions
    at its projection (k = the most face nodes; unused columns carry weight 0)."""
    master = MasterSurface(master_faces)
    a, b = nodes[master.triangles[:, 0]], nodes[master.triangles[:, 1]]
    radius = 2.0 * np.linalg.norm(b - a, axis=1).max() + tolerance
    tri, w, gap, _, _ = project(nodes[slave_nodes], nodes, master.triangles, radius)
    near = (tri >= 0) & (np.abs(gap) <= tolerance)
    # drop slave nodes that are already nodes of the master surface (bonded by sharing)
    near &= ~np.isin(slave_nodes, master.faces[master.faces >= 0])
    face_nodes, values = master.weights(tri[near], w[near])
    return slave_nodes[near], face_nodes, values
