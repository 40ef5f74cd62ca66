"""The dorsal circular ("spider") plate of the four-corner arthrodesis.

A titanium ring plate recessed into the dorsal surface of the four fused bones, centred
where the lunate, capitate, hamate and triquetrum meet, with seven locking screws around
the ring: two in the lunate, two in the capitate, one in the hamate and two in the
triquetrum (the reference study's dorsal construct).

Dimensions (defaults; each is a parameter):
- outer diameter 17 mm: circular four-corner plates span about 12.5 to 24 mm (Aptus
  12.5-14.5 mm, DePuy Synthes 15-17 mm, Spider and Xpode plates larger). Seven 4 mm screw
  heads need a pitch circle of 11 mm (0.9 mm between heads), which 17 mm holds with a 1 mm
  rim; a larger plate overhangs the radial slope of the capitate once the scaphoid is gone;
- central window 5 mm: the opening through which the fusion site is seen and packed with
  bone graft (1 mm rim inside the heads);
- thickness 1.5 mm, the low profile of these plates (Aptus 1.4 mm), titanium grade 4;
- a scalloped outer edge: a lobe around each hole, 1 mm narrower between the holes, the
  outline of the spider plates;
- seven holes evenly spaced on the pitch circle, each taking a 2.4 mm variable-angle
  locking screw (`vsurgery_fca_plates.screws`) within 15 deg of the plate's normal. The
  holes' axes are parallel to the normal, not to the dome's: the carpal bones are
  deepest away from the four-corner point (9 to 15 mm dorso-palmarly 8 to 12 mm from it
  on the shipped wrist, 6 to 9 mm under the holes), where the cone lets a surgeon aim up
  to 15 deg outward; normals of the 30 mm dome would converge 10.6 deg toward the pit,
  leaving 4.4 deg (one capitate screw then had 5.0 mm of bone at best).

Placement (`place`), as the surgeon does it:
1. centre on the four-corner point: the point of the dorsal surface closest to all four
   bones at once (a height map of the four bones seen from dorsal; the middle of the few
   points that tie);
2. tilt the plate to the plane that needs the least reaming (the normal, within 35 deg of
   the anatomical dorsal axis, for which the dorsal surface under the plate stands least
   above its lowest point on average) and sink it until no part stands more than half the
   flush tolerance above that surface, joint lines and the four-corner pit closed over
   (`vsurgery.surgery.state.implant.FLUSH_CLOSING_MM`) as the extensor tendons glide over
   them: the reaming "until the plate sits flush";
3. shift (up to 4 mm) and turn the plate, and choose which bone each hole's screw goes
   into (the bones in their order about the centre, two screws each but the hamate's
   one), so that the screws hold: every layout is scored at once by how much shaft in
   bone a screw from each hole could reach within its cone (`screw_reach`), and the best
   `CANDIDATES` layouts, sunk flush where they lie, are tried in turn until one whose
   screws all hold, at least 6 mm and 60 % of the shaft below the plate in bone
   (`vsurgery.surgery.screws.screw_set.choose_screw_set`); failing that, the plate is also
   tilted up to `TILT_DEG` further (the holes' cones lean with it toward deeper bone),
   the layouts of every tilt ranked together, and of the first `FALLBACK_CANDIDATES`
   that seat every screw, the first whose screws all hold, else the one whose screws
   hold best.
Each screw is then aimed within its cone, the set together, for the most purchase and
sized to end the margin short of the far cortex (`vsurgery.surgery.screws.screw_set.fit_screws`);
one that still does not hold is left out where its bone keeps another that does (the
shipped wrist made 10 % smaller: one triquetrum hole), its hole drilled all the same.
The reamer is a disc 0.5 mm wider than the plate that cuts the four bones above the seat.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import manifold3d
import numpy as np
from scipy.spatial import cKDTree

from vsurgery.errors import SurgeryError
from vsurgery.geometry.heightmap import HeightMap, height_map, square_grid
from vsurgery.geometry.rays import first_crossings
from vsurgery.geometry.transforms import cone_directions, frame_from_normal
from vsurgery.surgery.screws.screw_set import (
    CONE_RINGS,
    Hole,
    blanks,
    choose_screw_set,
    fit_screws,
)
from vsurgery.surgery.screws.trajectory import ScrewSpec
from vsurgery.surgery.state.implant import (
    FLUSH_CLOSING_MM,
    Implant,
    Placement,
    Reamer,
    ScrewChoice,
)
from vsurgery_fca_plates.screws import (
    CONE_DEG,
    HEAD_DIAMETER,
    PLATE_EDGE_MM,
    circle,
    drilled,
    fixation,
    placed,
    screw_spec,
    slab,
)

NAME = "dorsal-spider"
FOUR_CORNERS = ("lunate", "capitate", "hamate", "triquetrum")
#: Screws per bone; around the ring the bones follow their order about the centre.
SCREWS_PER_BONE = {"lunate": 2, "capitate": 2, "hamate": 1, "triquetrum": 2}
HOLES = sum(SCREWS_PER_BONE.values())
#: The reamed surface lies this far under the plate's seat, mm: the plate rests on bone
#: (a contact for the FE model) without the two surfaces coinciding.
SEAT_GAP_MM = 0.05
MAP_SPACING_MM = 0.5
#: How far from the anatomical dorsal axis the plate normal is sought, deg.
TILT_SEARCH_DEG = 35.0
#: How far the centre may shift from the four-corner point to fit the screws, mm.
SHIFT_MM = 4.0
#: Layouts whose screw sets are tried, best estimate first, and how far in turn one must
#: lie from a better one of the same assignment and shift, deg.
CANDIDATES = 40
CANDIDATE_TURN_DEG = 6.0
#: When none holds every screw, the best layouts (of every tilt) whose screw sets are
#: chosen in full.
FALLBACK_CANDIDATES = 20
#: When no layout at the least-reaming tilt holds every screw, the plate is tilted up to
#: this much further (deg), in rings of directions about that tilt.
TILT_DEG = 8.0
TILT_RINGS = 2
TILT_AZIMUTHS = 6


def _pitch_radius(diameter: float, window: float) -> float:
    return 0.25 * (diameter + window)


def hole_positions(diameter: float, window: float) -> np.ndarray:
    """Return the holes' centres (7, 2) mm in the plate's plane, the first on e1."""
    angles = 2.0 * np.pi * np.arange(HOLES) / HOLES
    return _pitch_radius(diameter, window) * np.column_stack([np.cos(angles), np.sin(angles)])


def domed(solid: manifold3d.Manifold, dome_radius: float) -> manifold3d.Manifold:
    """Return a flat solid of the plate's plane bent onto the dome: each point lowered by
    the dome's drop at its distance from the centre (refined first, so that it bends)."""

    def bend(points: np.ndarray) -> np.ndarray:
        points = np.array(points, dtype=np.float64)
        points[:, 2] -= dome_drop(np.hypot(points[:, 0], points[:, 1]), dome_radius)
        return points

    return solid.refine_to_length(PLATE_EDGE_MM).warp_batch(bend)


def _dorsal_map(
    construct,
    centre: np.ndarray,
    frame: np.ndarray,
    half: float,
    reach: float = 60.0,
) -> HeightMap:
    """Return the height map of the four bones over a square of `half` mm about `centre`
    in `frame` (e3 pointing dorsally), from `reach` mm above (0: the bones under the plane
    through `centre`)."""
    meshes = {b: construct.mesh(b, "the dorsal spider plate") for b in FOUR_CORNERS}
    return height_map(meshes, centre, frame, square_grid(half, MAP_SPACING_MM), reach)


def four_corner_point(surface: HeightMap) -> np.ndarray:
    """Return the grid point (2,) of a height map of the four bones that is closest to all
    of them at once (the least largest distance to any bone's part of the map)."""
    reach = []
    for index, bone in enumerate(surface.bones):
        owned = surface.uv[surface.owner == index]
        if not len(owned):
            raise SurgeryError(f"{NAME}: the {bone} shows no dorsal surface")
        reach.append(cKDTree(owned).query(surface.uv)[0])
    # The least largest distance is flat over a few grid points: take the middle of those
    # within half a grid step of it (the first would depend on the grid's direction, and
    # a left wrist would not mirror a right one).
    worst = np.max(reach, axis=0)
    near = np.flatnonzero(worst <= worst.min() + 0.5 * MAP_SPACING_MM)
    middle = surface.uv[near].mean(axis=0)
    return surface.uv[near[int(np.argmin(np.linalg.norm(surface.uv[near] - middle, axis=1)))]]


def dome_drop(radius: np.ndarray, dome_radius: float) -> np.ndarray:
    """Return how far the domed plate's surface lies below its centre at `radius` mm from
    it (a sphere of `dome_radius` mm, convex dorsally), mm."""
    radius = np.minimum(np.asarray(radius, dtype=np.float64), dome_radius)
    return dome_radius - np.sqrt(dome_radius**2 - radius**2)


def reaming_depth(
    construct, point: np.ndarray, normal: np.ndarray, shape: tuple[float, float, float]
) -> tuple[float, np.ndarray, HeightMap]:
    """Return (mean reaming depth mm, heights, map) of a plate of `shape` (diameter,
    window, dome radius, mm) centred under `point` with `normal` and sunk flush: how far
    the closed dorsal surface stands above the plate's outer surface, on average, when the
    plate touches it at its lowest point. `heights` are those of the closed surface under
    the footprint, plus the dome's drop there (so their minimum sets the plate's depth)."""
    diameter, window, dome = shape
    frame = frame_from_normal(normal, construct.frame.radial)
    surface = _dorsal_map(construct, point, frame, 0.5 * diameter + 8.0)
    radius = np.linalg.norm(surface.uv, axis=1)
    under = (radius <= 0.5 * diameter) & (radius >= 0.5 * window)
    heights = surface.closed(FLUSH_CLOSING_MM)[under] + dome_drop(radius[under], dome)
    heights = heights[np.isfinite(heights)]
    if len(heights) < 0.5 * under.sum():
        return np.inf, heights, surface
    return float(heights.mean() - heights.min()), heights, surface


def seat_normal(construct, point: np.ndarray, shape: tuple[float, float, float]) -> np.ndarray:
    """Return the plate normal that needs the least mean reaming depth (`reaming_depth`):
    the best of directions within `TILT_SEARCH_DEG` of the dorsal axis (24 of them), then
    of directions within a third of that about the best (24 more)."""
    best = construct.frame.dorsal
    for cone in (TILT_SEARCH_DEG, TILT_SEARCH_DEG / 3.0):
        candidates = cone_directions(best, cone, 2, 12, construct.frame.radial)
        depths = [reaming_depth(construct, point, n, shape)[0] for n in candidates]
        best = candidates[int(np.argmin(depths))]
    return best


def _sunk(construct, point, normal, shape, thickness, flush_tolerance):
    """Return (frame, origin) of a plate of `shape` centred under `point` (on the dorsal
    surface) with `normal`, sunk until no part stands more than half the tolerance above
    the closed dorsal surface. `origin` is the centre of its underside."""
    _, heights, surface = reaming_depth(construct, point, normal, shape)
    if not len(heights):
        raise SurgeryError(f"{NAME}: no dorsal bone surface under the plate")
    top = float(heights.min()) + 0.5 * flush_tolerance
    return surface.frame, point + (top - thickness) * normal


def footprint(uv: np.ndarray, diameter: float, window: float) -> np.ndarray:
    """Return which points (n, 2) of the plate's plane lie under the plate: inside its
    scalloped outline (a core 1 mm inside the diameter and a lobe around each hole) and
    outside the window."""
    radius = np.linalg.norm(uv, axis=1)
    holes = hole_positions(diameter, window)
    lobe = 0.5 * diameter - _pitch_radius(diameter, window)
    near_hole = np.min(np.linalg.norm(uv[:, None, :] - holes[None], axis=2), axis=1) <= lobe
    return ((radius <= 0.5 * diameter - 1.0) | near_hole) & (radius >= 0.5 * window)


def _flush(construct, origin, frame, shape, thickness, flush_tolerance) -> np.ndarray:
    """Return the origin of the plate (turned as `frame`) moved along its normal so that
    its outer surface stands half the flush tolerance above the closed dorsal surface at
    the lowest point under its exact outline."""
    diameter, window, dome = shape
    surface = _dorsal_map(construct, origin, frame, 0.5 * diameter + 4.0)
    under = footprint(surface.uv, diameter, window)
    radius = np.linalg.norm(surface.uv[under], axis=1)
    heights = surface.closed(FLUSH_CLOSING_MM)[under] + dome_drop(radius, dome)
    heights = heights[np.isfinite(heights)]
    if not len(heights):
        raise SurgeryError(f"{NAME}: no dorsal bone surface under the plate")
    top = float(heights.min()) + 0.5 * flush_tolerance
    return origin + (top - thickness) * frame[:, 2]


def flush_lifts(construct, origin, frame, shape, shifts: np.ndarray) -> np.ndarray:
    """Return, for each in-plane shift (s, 2) of a plate sunk flush at (origin, frame), how
    far (mm, along its normal) it must rise (+) or sink (-) to sit flush again there."""
    diameter, window, dome = shape
    reach = 0.5 * diameter + float(np.abs(shifts).max()) + 1.0
    surface = _dorsal_map(construct, origin, frame, reach)
    closed = surface.closed(FLUSH_CLOSING_MM)
    lowest = np.empty(len(shifts))
    for i, shift in enumerate(shifts):
        radius = np.linalg.norm(surface.uv - shift, axis=1)
        under = (radius <= 0.5 * diameter) & (radius >= 0.5 * window) & np.isfinite(closed)
        lowest[i] = np.min(closed[under] + dome_drop(radius[under], dome), initial=np.inf)
    return lowest - lowest[np.argmin(np.linalg.norm(shifts, axis=1))]


def screw_reach(
    construct,
    origin: np.ndarray,
    frame: np.ndarray,
    grid: np.ndarray,
    dome_radius: float,
    spec: ScrewSpec,
) -> np.ndarray:
    """Return (4, n): for each bone and each point of `grid` (n, 2) in the plate's plane,
    the most shaft in bone (mm) a screw from a hole there could have in that bone: its
    first stretch in the bone, at the stock length that ends `spec.margin` short of where
    it leaves, the best of the directions of the hole's cone that `choose_screw_set` tries
    (the axes only: the screw set judges the shafts)."""
    drop = dome_drop(np.linalg.norm(grid, axis=1), dome_radius)
    thickness = spec.head_height
    heads = origin + grid @ frame[:, :2].T + (thickness - drop)[:, None] * frame[:, 2]
    # Every hole's axis is the plate's normal: the same cone of directions at each point,
    # those the screw set will try.
    cone = cone_directions(-frame[:, 2], CONE_DEG, CONE_RINGS, 12, frame[:, 0])
    meshes = {b: construct.mesh(b) for b in FOUR_CORNERS}
    bone, enter, leave = first_crossings(
        meshes, np.repeat(heads, len(cone), axis=0), np.tile(cone, (len(grid), 1))
    )
    # The bone a screw starts in (within the plate and 1 mm of reamed bone) holds it, at
    # the longest stock length short of where it leaves.
    lengths = np.asarray(spec.lengths)
    fitting = np.searchsorted(lengths, leave - spec.margin + 1e-9, side="right") - 1
    started = (bone >= 0) & (enter <= thickness + 1.0) & (fitting >= 0)
    held = np.where(started, lengths[np.maximum(fitting, 0)] - np.maximum(enter, thickness), 0.0)
    reach = np.zeros((len(FOUR_CORNERS), len(bone)))
    reach[np.maximum(bone, 0), np.arange(len(bone))] = np.where(
        started, np.maximum(held, 0.0), 0.0
    )
    return reach.reshape(len(FOUR_CORNERS), len(grid), len(cone)).max(axis=2)


def _patterns(seat: HeightMap, centre: np.ndarray) -> list[tuple[str, ...]]:
    """Return the cyclic assignments of the seven holes to the bones: the bones in their
    order about `centre` (2,) on the map, each repeated by its screw count, every start."""
    angles = []
    for index in range(len(FOUR_CORNERS)):
        owned = seat.uv[seat.owner == index]
        if not len(owned):
            raise SurgeryError(f"{NAME}: the {seat.bones[index]} is not under the plate's seat")
        mean = owned.mean(axis=0) - centre
        angles.append(np.arctan2(mean[1], mean[0]))
    order = [seat.bones[i] for i in np.argsort(angles)]
    patterns = set()
    for shift, start in itertools.product(range(len(order)), range(HOLES)):
        ring = [b for b in np.roll(order, -shift) for _ in range(SCREWS_PER_BONE[str(b)])]
        patterns.add(tuple(str(b) for b in np.roll(ring, start)))
    return sorted(patterns)


def layout_score(held: np.ndarray, needed: float, axis: int = -1) -> np.ndarray:
    """Return the score of layouts from the shaft in bone (mm) each hole's screw could
    reach, `held` (holes along `axis`): 100 for each screw that reaches `needed` mm, plus
    the shaft in bone they reach (up to 15 mm each)."""
    return 100.0 * (held >= needed).sum(axis=axis) + np.minimum(held, 15.0).sum(axis=axis)


def best_layouts(
    grid: np.ndarray,
    reach: np.ndarray,
    patterns: list[tuple[str, ...]],
    holes: np.ndarray,
    shifts: np.ndarray,
    turns: np.ndarray,
    needed: float,
    lifts: np.ndarray,
    count: int,
) -> list[tuple[int, float, tuple[str, ...], np.ndarray]]:
    """Return the `count` best layouts, best first, as (index of the shift, turn (radians),
    bone of each hole, the shaft in bone (mm) each hole's screw could reach): every
    `shifts` (s, 2) of the centre (each raising the plate by `lifts` (s,) mm, and its
    screws' reach with it), `turns` (t,) of the plate and assignment in `patterns`, at
    once, scored by the screws' `reach` (`screw_reach` on `grid`): first the screws that
    reach `needed` mm of shaft in bone, then the shaft in bone they reach (up to 15 mm
    each). A layout of the same assignment as a better one differs from it by at least a
    millimetre of shift or `CANDIDATE_TURN_DEG` of turn."""
    c, s = np.cos(turns), np.sin(turns)
    turned = np.einsum("kj,tij->tki", holes, np.stack([[c, -s], [s, c]]).transpose(2, 0, 1))
    positions = shifts[:, None, None, :] + turned[None]  # (shift, turn, hole, 2)
    distance, nearest = cKDTree(grid).query(positions.reshape(-1, 2))
    depth = reach[:, nearest].reshape(len(FOUR_CORNERS), *positions.shape[:3])
    depth = np.where(distance.reshape(positions.shape[:3]) <= MAP_SPACING_MM, depth, 0.0)
    depth = np.where(depth > 0.0, depth + lifts[None, :, None, None], 0.0)
    index = np.array([[FOUR_CORNERS.index(b) for b in p] for p in patterns])  # (p, hole)
    held = depth[index, :, :, np.arange(HOLES)[None, :]]  # (p, hole, shift, turn)
    score = layout_score(held, needed, axis=1)
    chosen: list[tuple[int, int, int]] = []
    apart = np.radians(CANDIDATE_TURN_DEG)
    for flat in np.argsort(-score, axis=None, kind="stable"):
        p, i, j = (int(k) for k in np.unravel_index(flat, score.shape))
        if any(
            p == q
            and np.linalg.norm(shifts[i] - shifts[a]) < 1.0
            and abs(turns[j] - turns[b]) < apart
            for q, a, b in chosen
        ):
            continue
        chosen.append((p, i, j))
        if len(chosen) == count:
            break
    return [(i, float(turns[j]), patterns[p], held[p, :, i, j]) for p, i, j in chosen]


def _screw_names(bones: tuple[str, ...]) -> list[str]:
    count: dict[str, int] = {}
    names = []
    for bone in bones:
        count[bone] = count.get(bone, 0) + 1
        names.append(f"{bone}-{count[bone]}")
    return names


def _on_surface(construct, frame: np.ndarray, origin: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Return the point of the closed dorsal surface over plate-plane point `uv` (2,)."""
    surface = _dorsal_map(construct, origin + frame[:, :2] @ uv, frame, 4.0)
    height = float(surface.closed(FLUSH_CLOSING_MM, np.zeros((1, 2)))[0])
    return surface.origin + height * frame[:, 2]


def _layouts(construct, origin, frame, shape, spec, shifts, lifts, count):
    """Return `best_layouts` for a plate at (origin, frame) of `shape`, moved by `shifts`
    and turned by 1 deg steps."""
    diameter, window, dome = shape
    pitch = _pitch_radius(diameter, window)
    reach_out = pitch + float(np.abs(shifts).max()) + MAP_SPACING_MM
    grid = square_grid(reach_out, MAP_SPACING_MM)
    grid = grid[np.abs(np.linalg.norm(grid, axis=1) - pitch) <= reach_out - pitch]
    reach = screw_reach(construct, origin, frame, grid, dome, spec)
    seat = _dorsal_map(construct, origin - 2.5 * frame[:, 2], frame, reach_out + 4.0, reach=0.0)
    patterns = _patterns(seat, np.zeros(2))
    # Turning the ring by a hole's pitch gives the same holes: the patterns assign them.
    turns = np.radians(np.arange(0.0, 360.0 / HOLES, 1.0))
    holes = hole_positions(diameter, window)
    return best_layouts(
        grid, reach, patterns, holes, shifts, turns, spec.min_shaft_in_bone, lifts, count
    )


def _holes(placement: Placement, shape: tuple[float, float, float], thickness: float):
    """Return the plate's holes where it is placed; each hole's bone is the one its screw
    is named after (the placement's layout)."""
    diameter, window, dome = shape
    origin, frame = placement.origin, placement.frame
    holes_uv = hole_positions(diameter, window)
    drop = dome_drop(np.linalg.norm(holes_uv, axis=1), dome)
    return [
        Hole(
            name=name,
            head=origin + frame[:, :2] @ uv + (thickness - d) * frame[:, 2],
            axis=-frame[:, 2],
            cone_deg=CONE_DEG,
            holds=(name.rsplit("-", 1)[0],),
        )
        for name, uv, d in zip(placement.screws, holes_uv, drop, strict=True)
    ]


def place(
    construct,
    diameter: float,
    window: float,
    dome_radius: float,
    thickness: float,
    flush_tolerance: float,
    screw_margin: float,
    ream_clearance: float,
) -> Placement:
    """Return the default placement (see the module's docstring)."""
    construct.require(FOUR_CORNERS, "the dorsal spider plate")
    half = 0.5 * diameter + 8.0
    centroids = np.array([construct.landmarks(b).centroid for b in FOUR_CORNERS])
    upright = frame_from_normal(construct.frame.dorsal, construct.frame.radial)
    above = centroids.mean(axis=0) + 25.0 * construct.frame.dorsal
    wide = _dorsal_map(construct, above, upright, 2.0 * half)
    point = _on_surface(construct, upright, above, four_corner_point(wide))
    shape = (diameter, window, dome_radius)
    spec = screw_spec(thickness, screw_margin)
    ticks = np.arange(-SHIFT_MM, SHIFT_MM + 1e-9, MAP_SPACING_MM)
    shifts = np.array(list(itertools.product(ticks, ticks)))
    shifts = shifts[np.linalg.norm(shifts, axis=1) <= SHIFT_MM + 1e-9]
    block, joints = fixation(construct, FOUR_CORNERS)
    plate = (shape, thickness, flush_tolerance)

    def fit(layout: Layout) -> tuple:
        placement, holes = layout.fitted
        return (construct.bones, holes, placement, spec, HEAD_DIAMETER, block, joints)

    normal = seat_normal(construct, point, shape)
    tried = _tilt_layouts(construct, point, normal, plate, spec, shifts, 0)
    for layout in tried:
        if choose_screw_set(*fit(layout), only_holding=True) is not None:
            return layout.fitted[0]
    # No layout at the least-reaming tilt holds every screw: the plate tilted a few
    # degrees more leans its holes' cones with it, toward deeper bone. The layouts of
    # every tilt are ranked together by what their screws could reach, and the screw
    # sets of the best where every screw has somewhere to go are chosen in full: the
    # first where every screw holds, else the one whose screws hold best (the checks
    # will say which do not).
    tilts = cone_directions(normal, TILT_DEG, TILT_RINGS, TILT_AZIMUTHS, construct.frame.radial)
    ranked = list(tried)
    for rank, direction in enumerate(tilts[1:], start=1):
        try:
            ranked.extend(_tilt_layouts(construct, point, direction, plate, spec, shifts, rank))
        except SurgeryError:  # tilted off the four bones' dorsal surface
            continue
    ranked.sort(key=lambda layout: (-layout.score, layout.tilt))
    best: list[tuple[tuple[int, float], Placement]] = []
    for layout in ranked:
        try:
            chosen = choose_screw_set(*fit(layout))
        except SurgeryError:
            continue
        assert chosen is not None
        if chosen.holding == HOLES:
            return layout.fitted[0]
        best.append(((chosen.holding, chosen.in_bone), layout.fitted[0]))
        if len(best) == FALLBACK_CANDIDATES:
            break
    if not best:
        raise SurgeryError(
            f"{NAME}: in none of the {len(ranked)} best layouts can every screw be aimed "
            "into its bone"
        )
    return max(best, key=lambda ranked: ranked[0])[1]


@dataclass(frozen=True, eq=False)
class Layout:
    """A layout of the plate from `best_layouts` (`found`: shift index, turn, bones, the
    shaft in bone each hole's screw could reach), with the plate where it was found
    (`seat`: origin, frame, the shifts and their lifts) and its `plate` (shape, thickness,
    flush tolerance); `tilt` is 0 for the least-reaming tilt, else its rank among the
    tilts tried, and `score` its `layout_score`."""

    construct: Any
    seat: tuple
    plate: tuple
    found: tuple
    tilt: int
    score: float

    @cached_property
    def fitted(self) -> tuple[Placement, list[Hole]]:
        """The placement (shifted, turned, sunk flush) and its holes, the screws least
        likely to hold first, so that a layout where one cannot is left at once."""
        origin, frame, shifts, lifts = self.seat
        shape, thickness, flush_tolerance = self.plate
        index, turn, bones, reach = self.found
        # Move the plate in its own plane, keeping its tilt, turn it and sink it flush.
        moved = origin + frame[:, :2] @ shifts[index] + lifts[index] * frame[:, 2]
        e1 = np.cos(turn) * frame[:, 0] + np.sin(turn) * frame[:, 1]
        turned = frame_from_normal(frame[:, 2], e1)
        moved = _flush(self.construct, moved, turned, shape, thickness, flush_tolerance)
        placement = Placement(
            origin=moved,
            frame=turned,
            screws={name: ScrewChoice() for name in _screw_names(bones)},
        )
        holes = _holes(placement, shape, thickness)
        return placement, [holes[k] for k in np.argsort(reach)]


def _tilt_layouts(construct, point, normal, plate, spec, shifts, tilt: int) -> list[Layout]:
    """Return the `CANDIDATES` best layouts (`best_layouts`) of the plate (`plate`: shape,
    thickness, flush tolerance) centred under `point` with `normal`, sunk flush, best
    first."""
    shape, thickness, flush_tolerance = plate
    frame, origin = _sunk(construct, point, normal, shape, thickness, flush_tolerance)
    lifts = flush_lifts(construct, origin, frame, shape, shifts)
    seat, needed = (origin, frame, shifts, lifts), spec.min_shaft_in_bone
    return [
        Layout(construct, seat, plate, found, tilt, float(layout_score(found[3], needed)))
        for found in _layouts(construct, origin, frame, shape, spec, shifts, lifts, CANDIDATES)
    ]


def build(
    construct,
    placement: Placement,
    diameter: float,
    window: float,
    dome_radius: float,
    thickness: float,
    flush_tolerance: float,
    screw_margin: float,
    ream_clearance: float,
) -> Implant:
    """Return the plate at `placement` with its seven screws and the dorsal reamer; each
    hole's bone is the one its screw is named after."""
    construct.require(FOUR_CORNERS, "the dorsal spider plate")
    origin, frame = placement.origin, placement.frame
    shape = (diameter, window, dome_radius)
    holes = _holes(placement, shape, thickness)
    spec = screw_spec(thickness, screw_margin)
    block, joints = fixation(construct, FOUR_CORNERS)
    screws, final = fit_screws(
        construct.bones, holes, placement, spec, HEAD_DIAMETER, block, joints
    )
    holes_uv = hole_positions(diameter, window)
    outline = circle(0.5 * diameter - 1.0)
    for uv in holes_uv:
        outline = outline + circle(0.5 * diameter - _pitch_radius(diameter, window), tuple(uv))
    outline = outline - circle(0.5 * window)
    plate = placed(domed(slab(outline, 0.0, thickness), dome_radius), origin, frame)
    plate = drilled(plate, (*screws, *blanks(holes, final, spec, HEAD_DIAMETER)), NAME)
    seat = slab(circle(0.5 * diameter + ream_clearance), -SEAT_GAP_MM, thickness + 30.0)
    return Implant(
        family=NAME,
        placement=final,
        plate=plate,
        screws=screws,
        reamers=(Reamer(placed(domed(seat, dome_radius), origin, frame), FOUR_CORNERS),),
        seat_bones=FOUR_CORNERS,
        flush_tolerance=flush_tolerance,
    )
