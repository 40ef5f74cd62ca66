"""A plate's screws chosen together: each aimed within its hole's cone, all clear of each other.

A surgeon aims each variable-angle screw for the longest purchase short of the far cortex,
but not at the cost of its neighbours: two screws aimed each for itself may cross, and the
one placed second then has nowhere to go. So every hole's possible trajectories are listed
first (`vsurgery.surgery.screws.trajectory.screw_options`), and the set is the combination, one
per hole, that keeps every pair of screws `ScrewSpec.clearance` apart and holds best: the
most screws that hold (`Aim.holds`: enough shaft in bone, and a large enough share of it),
then the most shaft in bone in all. A branch-and-bound search finds it (a few hundred
options in all; a bound on what the holes left can add prunes the rest).

An implant's placement can use the same search to judge where a plate may go
(`choose_screw_set`: do all its screws hold there?), and its `build` to fit the screws
(`fit_screws`), leaving out a screw that does not hold where its bone keeps one that does,
and to drill the holes left empty (`blanks`). Lengths in mm, angles in degrees.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import trimesh

from vsurgery.errors import SurgeryError
from vsurgery.geometry.collision import segment_distances
from vsurgery.geometry.transforms import cone_directions
from vsurgery.surgery.screws.trajectory import Aim, ScrewSpec, screw_options, size_screw
from vsurgery.surgery.state.implant import (
    Placement,
    Screw,
    ScrewChoice,
    head_radius_under,
    screw_axis,
    screw_choice,
)

#: Directions tried in each hole's cone: the nominal axis and rings of 12 (37 in all).
CONE_RINGS = 3
#: A screw that holds counts for more than any shaft length: the set holds first.
HOLDING_WEIGHT = 100.0
#: Partial combinations the search may visit before it keeps the best found so far.
SEARCH_BUDGET = 20000


@dataclass(frozen=True)
class Hole:
    """A screw hole of a plate where the plate is placed: `head` (3,) mm where a screw's
    head sits (flush with the plate's outer surface), the nominal `axis` (unit (3,), into
    the bone), the angulation `cone_deg` it allows, and the bones its screw must hold."""

    name: str
    head: np.ndarray
    axis: np.ndarray
    cone_deg: float
    holds: tuple[str, ...]


@dataclass(frozen=True)
class ScrewSet:
    """The chosen trajectory of each hole (`aims`, in the holes' order)."""

    holes: tuple[Hole, ...]
    aims: tuple[Aim, ...]

    @property
    def holding(self) -> int:
        """How many of the screws hold (`Aim.holds`)."""
        return sum(aim.holds for aim in self.aims)

    @property
    def in_bone(self) -> float:
        """The shaft in bone of all the screws together, mm."""
        return float(sum(aim.in_bone for aim in self.aims))


def hole_options(
    bones: Mapping[str, trimesh.Trimesh],
    hole: Hole,
    choice: ScrewChoice,
    frame: np.ndarray,
    spec: ScrewSpec,
    block: tuple[str, ...] = (),
    keep_clear: Sequence[trimesh.Trimesh] = (),
) -> list[Aim]:
    """Return the trajectories a screw in `hole` may take, best first: the surgeon's own if
    `choice` gives a tilt, else those of the hole's cone (`screw_options`)."""
    where = f"screw {hole.name}"
    if choice.aimed:
        axis = screw_axis(hole.axis, choice, frame)
        return [size_screw(bones, hole.head, axis, hole.holds, spec, where, block, choice.length)]
    directions = cone_directions(hole.axis, hole.cone_deg, CONE_RINGS, 12, reference=frame[:, 0])
    return screw_options(
        bones, hole.head, directions, hole.holds, spec, where, block, keep_clear, choice.length
    )


def choose_screw_set(
    bones: Mapping[str, trimesh.Trimesh],
    holes: Sequence[Hole],
    placement: Placement,
    spec: ScrewSpec,
    head_diameter: float,
    block: tuple[str, ...] = (),
    keep_clear: Sequence[trimesh.Trimesh] = (),
    only_holding: bool = False,
) -> ScrewSet | None:
    """Return the screw set of `holes` with the plate at `placement`: the combination of
    trajectories (`hole_options`) whose screws keep `spec.clearance` from each other and
    of which the most hold, then with the most shaft in bone.

    With `only_holding`, every screw must hold: None as soon as one cannot (the holes are
    tried in order, so a placement search should list the doubtful ones first), or when
    no set of holding screws keeps them apart. Otherwise raises `SurgeryError` naming the
    screw when a hole has no trajectory at all, or when no combination keeps the screws
    apart.
    """
    holes = tuple(holes)
    options = []
    for hole in holes:
        choice = placement.choice(hole.name)
        if not only_holding:
            options.append(
                hole_options(bones, hole, choice, placement.frame, spec, block, keep_clear)
            )
            continue
        try:
            found = hole_options(bones, hole, choice, placement.frame, spec, block, keep_clear)
        except SurgeryError:
            return None
        holding = [aim for aim in found if aim.holds]
        if not holding:
            return None
        options.append(holding)
    values = [np.array([HOLDING_WEIGHT * a.holds + a.score for a in opts]) for opts in options]
    clear = _clearances(holes, options, spec, head_diameter)
    picked = _best_combination(values, clear)
    if picked is None:
        if only_holding:
            return None
        names = ", ".join(h.name for h in holes)
        raise SurgeryError(
            f"screws {names}: no set of directions in their cones keeps them "
            f"{spec.clearance:g} mm apart"
        )
    return ScrewSet(holes, tuple(opts[k] for opts, k in zip(options, picked, strict=True)))


def _clearances(
    holes: Sequence[Hole], options: Sequence[Sequence[Aim]], spec: ScrewSpec, head_diameter: float
) -> dict[tuple[int, int], np.ndarray]:
    """Return, for each pair of holes (i < j), which of their options are clear of each
    other, (n_i, n_j) bool: the shafts (plate underside to tip) and the heads (their
    tapered part, `head_radius_under`) keep `spec.clearance` apart."""
    r_head = head_radius_under(head_diameter, spec.head_height, spec.diameter)
    segments = []
    for hole, opts in zip(holes, options, strict=True):
        axes = np.array([a.axis for a in opts])
        lengths = np.array([a.length for a in opts])
        under = hole.head + spec.head_height * axes
        segments.append(
            (np.broadcast_to(hole.head, axes.shape), under, hole.head + lengths[:, None] * axes)
        )
    clear = {}
    for i in range(len(holes)):
        for j in range(i + 1, len(holes)):
            (hi, ui, ti), (hj, uj, tj) = segments[i], segments[j]
            ni, nj = len(ui), len(uj)
            a, b = np.repeat(np.arange(ni), nj), np.tile(np.arange(nj), ni)
            shafts = segment_distances(ui[a], ti[a], uj[b], tj[b])
            heads = segment_distances(hi[a], ui[a], hj[b], uj[b])
            ok = (shafts >= spec.diameter + spec.clearance) & (
                heads >= 2.0 * r_head + spec.clearance
            )
            clear[(i, j)] = ok.reshape(ni, nj)
    return clear


def _best_combination(
    values: Sequence[np.ndarray], clear: Mapping[tuple[int, int], np.ndarray]
) -> list[int] | None:
    """Return the option of each hole (indices) that maximises the sum of `values` with
    every pair clear, or None if no combination is: depth first, the best options first;
    each choice strikes out the options of the holes left that it is not clear of, and a
    branch ends when a hole is left with none, or when the best options left cannot beat
    the best set found. After `SEARCH_BUDGET` choices the best set found is kept."""
    n = len(values)
    best: tuple[float, list[int] | None] = (-np.inf, None)
    visits = 0

    def visit(k: int, chosen: list[int], total: float, allowed: list[np.ndarray]) -> None:
        nonlocal best, visits
        if k == n:
            if total > best[0]:
                best = (total, list(chosen))
            return
        ceiling = sum(float(values[j][allowed[j]].max()) for j in range(k + 1, n))
        for option in np.flatnonzero(allowed[k])[
            np.argsort(-values[k][allowed[k]], kind="stable")
        ]:
            if visits >= SEARCH_BUDGET or total + values[k][option] + ceiling <= best[0]:
                return  # the options come in decreasing value: none after it does better
            visits += 1
            left = [allowed[j] & clear[(k, j)][option] for j in range(k + 1, n)]
            if all(mask.any() for mask in left):
                chosen.append(int(option))
                visit(k + 1, chosen, total + values[k][option], [*allowed[: k + 1], *left])
                chosen.pop()

    visit(0, [], 0.0, [np.ones(len(v), dtype=bool) for v in values])
    return best[1]


def fit_screws(
    bones: Mapping[str, trimesh.Trimesh],
    holes: Sequence[Hole],
    placement: Placement,
    spec: ScrewSpec,
    head_diameter: float,
    block: tuple[str, ...] = (),
    keep_clear: Sequence[trimesh.Trimesh] = (),
) -> tuple[tuple[Screw, ...], Placement]:
    """Return the screws, and the placement with every hole's final choice.

    A screw whose choice gives a tilt goes that way; the others are aimed within their
    hole's cone together (`choose_screw_set`). A screw without a chosen length gets the
    longest stock length that ends `spec.margin` short of the far cortex. `block` names
    the bones fused with the held ones, which a shaft may graze; an aimed shaft keeps out
    of `keep_clear`. A hole is left empty where its choice says so, and where it says
    nothing (`ScrewChoice.empty` None) when its screw would not hold and each bone it was
    to hold keeps another screw that does: the surgeon leaves out a screw a small bone has
    no room for rather than put in one that does not hold (`blanks` drill the plate's
    empty holes).
    """
    filled = [h for h in holes if placement.choice(h.name).empty is not True]
    chosen = choose_screw_set(bones, filled, placement, spec, head_diameter, block, keep_clear)
    assert chosen is not None  # it raises instead, unless only_holding
    emptied = _left_empty(chosen, placement)
    frame = placement.frame
    screws = tuple(
        _screw(hole, aim.axis, aim.length, spec, head_diameter, frame)
        for hole, aim in zip(chosen.holes, chosen.aims, strict=True)
        if hole.name not in emptied
    )
    choices = {
        s.name: replace(
            screw_choice(s.hole_axis, s.axis, frame, s.length),
            empty=placement.choice(s.name).empty,
        )
        for s in screws
    }
    final = {h.name: choices.get(h.name, ScrewChoice(empty=True)) for h in holes}
    return screws, replace(placement, screws=final)


def blanks(
    holes: Sequence[Hole], placement: Placement, spec: ScrewSpec, head_diameter: float
) -> tuple[Screw, ...]:
    """Return, for each of `holes` the placement leaves empty, a screw along the hole's
    nominal axis of the shortest stock length: the drill that makes the plate's hole where
    no screw goes."""
    return tuple(
        _screw(hole, hole.axis, min(spec.lengths), spec, head_diameter, placement.frame)
        for hole in holes
        if placement.choice(hole.name).empty
    )


def _screw(
    hole: Hole,
    axis: np.ndarray,
    length: float,
    spec: ScrewSpec,
    head_diameter: float,
    frame: np.ndarray,
) -> Screw:
    return Screw(
        name=hole.name,
        head=hole.head,
        axis=axis,
        length=length,
        diameter=spec.diameter,
        head_diameter=head_diameter,
        head_height=spec.head_height,
        holds=hole.holds,
        hole_axis=hole.axis,
        cone_deg=hole.cone_deg,
        seat=hole.head,
        reference=frame[:, 0],
    )


def _left_empty(chosen: ScrewSet, placement: Placement) -> set[str]:
    """Return the holes of `chosen` whose screw does not hold and is left out: those whose
    choice leaves it open (`ScrewChoice.empty` None) and each of whose bones another
    screw of the set holds."""
    holding = [hole for hole, aim in zip(chosen.holes, chosen.aims, strict=True) if aim.holds]
    return {
        hole.name
        for hole, aim in zip(chosen.holes, chosen.aims, strict=True)
        if not aim.holds
        and placement.choice(hole.name).empty is None
        and all(any(bone in other.holds for other in holding) for bone in hole.holds)
    }
