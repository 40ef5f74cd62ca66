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
  locking screw (`vsurgery_fca_plates.screws`) within 15 deg of the plate's normal.

Placement (`place`), as the surgeon does it:
1. centre on the four-corner point: the point of the dorsal surface closest to all four
   bones at once (a height map of the four bones seen from dorsal);
2. tilt the plate to the plane that needs the least reaming (the normal, within 35 deg of
   the anatomical dorsal axis, for which the dorsal surface under the plate stands least
   above its lowest point on average) and sink it until no part stands more than half the
   flush tolerance above that surface, joint lines and the four-corner pit closed over
   (`vsurgery.surgery.heightmap.FLUSH_CLOSING_MM`) as the extensor tendons glide over
   them: the reaming "until the plate sits flush";
3. shift (up to 2.5 mm) and turn the plate so that every screw lies over its own bone
   under the seat and 2.5 and 5 mm deeper, where the screw will be; the shift moves the
   centre to where the bones meet under the seat rather than on the surface, which the
   lunate's dorsal lip overhangs. Steps 2 and 3 are repeated once at the new centre.
Each screw is then aimed within its cone for the most purchase and sized to end the
margin short of the far cortex (`vsurgery.surgery.screw_set.fit_screws`). The reamer is a
disc 0.5 mm wider than the plate that cuts the four bones above the seat.
"""

from __future__ import annotations

import itertools

import manifold3d
import numpy as np
from scipy.spatial import cKDTree

from vsurgery.errors import SurgeryError
from vsurgery.geometry.transforms import cone_directions, frame_from_normal
from vsurgery.surgery.heightmap import FLUSH_CLOSING_MM, HeightMap, height_map, square_grid
from vsurgery.surgery.implant import Implant, Placement, Reamer, ScrewChoice
from vsurgery.surgery.screw_set import Hole, fit_screws
from vsurgery.surgery.trajectory import bone_paths
from vsurgery_fca_plates.screws import (
    CONE_DEG,
    HEAD_DIAMETER,
    PLATE_EDGE_MM,
    circle,
    drilled,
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
#: Depths under the seat at which each screw's bone is looked for, mm.
SEAT_DEPTHS_MM = (0.0, 2.5, 5.0, 7.5)
#: How far from the anatomical dorsal axis the plate normal is sought, deg.
TILT_SEARCH_DEG = 35.0
#: How far the centre may shift from the four-corner point to fit the screws, mm.
SHIFT_MM = 4.0


def _pitch_radius(diameter: float, window: float) -> float:
    return 0.25 * (diameter + window)


def hole_positions(diameter: float, window: float) -> np.ndarray:
    """Return the holes' centres (7, 2) mm in the plate's plane, the first on e1."""
    angles = 2.0 * np.pi * np.arange(HOLES) / HOLES
    return _pitch_radius(diameter, window) * np.column_stack([np.cos(angles), np.sin(angles)])


def _hole_axis(frame: np.ndarray, uv: np.ndarray, dome_radius: float) -> np.ndarray:
    """Return a hole's nominal axis: the dome's normal there, into the bone (the holes of
    a domed plate converge toward the dome's centre of curvature)."""
    radius = float(np.linalg.norm(uv))
    slope = radius / np.sqrt(dome_radius**2 - radius**2)
    outward = frame[:, :2] @ (uv / radius)
    upward = (slope * outward + frame[:, 2]) / np.sqrt(1.0 + slope**2)
    return -upward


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
    return surface.uv[int(np.argmin(np.max(reach, axis=0)))]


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


def _sunk(construct, point, shape, thickness, flush_tolerance):
    """Return (frame, origin) of a plate of `shape` centred under `point` (on the dorsal
    surface): tilted for the least reaming, sunk until no part stands more than half the
    tolerance above the closed dorsal surface. `origin` is the centre of its underside."""
    normal = seat_normal(construct, point, shape)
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
    thickness: float,
) -> np.ndarray:
    """Return (4, n): for each bone and each point of `grid` (n, 2) in the plate's plane,
    how deep (mm from the plate's outer surface) a screw there can go while staying in
    that bone: the longest first stretch in it along the hole's axis or tilted 10 deg
    four ways (the variable-angle cone lets the surgeon aim)."""
    drop = dome_drop(np.linalg.norm(grid, axis=1), dome_radius)
    heads = origin + grid @ frame[:, :2].T + (thickness - drop)[:, None] * frame[:, 2]
    axes = np.array([_hole_axis(frame, uv, dome_radius) for uv in grid])
    tilted = [axes]
    for direction in (frame[:, 0], -frame[:, 0], frame[:, 1], -frame[:, 1]):
        turned = axes + np.tan(np.radians(10.0)) * direction
        tilted.append(turned / np.linalg.norm(turned, axis=1, keepdims=True))
    meshes = {b: construct.mesh(b) for b in FOUR_CORNERS}
    starts = np.tile(heads, (len(tilted), 1))
    paths = bone_paths(meshes, starts, np.vstack(tilted))
    reach = np.zeros((len(FOUR_CORNERS), len(tilted) * len(grid)))
    for ray, path in enumerate(paths):
        # The bone a screw starts in (within the plate and 1 mm of reamed bone) holds it.
        if path and path[0].enter <= thickness + 1.0:
            reach[FOUR_CORNERS.index(path[0].bone), ray] = path[0].exit
    return reach.reshape(len(FOUR_CORNERS), len(tilted), len(grid)).max(axis=1)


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


def best_layout(
    grid: np.ndarray,
    reach: np.ndarray,
    patterns: list[tuple[str, ...]],
    holes: np.ndarray,
    shifts: np.ndarray,
    turns: np.ndarray,
    needed: float,
    lifts: np.ndarray | None = None,
) -> tuple[int, float, tuple[str, ...], float]:
    """Return (index of the shift, turn (radians), bone of each hole, score) of the layout
    whose screws reach deepest into their own bones: every `shifts` (s, 2) of the centre
    (each raising the plate by `lifts` (s,) mm, and its screws' reach with it), `turns`
    (t,) of the plate and cyclic assignment in `patterns`, at once. The score counts first
    the screws that reach `needed` mm (the shortest stock screw and its margin), then the
    depth they reach (up to 15 mm each)."""
    c, s = np.cos(turns), np.sin(turns)
    turned = np.einsum("kj,tij->tki", holes, np.stack([[c, -s], [s, c]]).transpose(2, 0, 1))
    positions = shifts[:, None, None, :] + turned[None]  # (shift, turn, hole, 2)
    distance, nearest = cKDTree(grid).query(positions.reshape(-1, 2))
    depth = reach[:, nearest].reshape(len(FOUR_CORNERS), *positions.shape[:3])
    depth = np.where(distance.reshape(positions.shape[:3]) <= MAP_SPACING_MM, depth, 0.0)
    if lifts is not None:
        depth = np.where(depth > 0.0, depth + lifts[None, :, None, None], 0.0)
    index = np.array([[FOUR_CORNERS.index(b) for b in p] for p in patterns])  # (p, hole)
    held = depth[index, :, :, np.arange(HOLES)[None, :]]  # (p, hole, shift, turn)
    score = 100.0 * (held >= needed).sum(axis=1) + np.minimum(held, 15.0).sum(axis=1)
    p, i, j = np.unravel_index(int(np.argmax(score)), score.shape)
    return int(i), float(turns[j]), patterns[p], float(score[p, i, j])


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


def _layout(construct, origin, frame, shape, thickness, margin, holes, shifts, turns, lifts=None):
    """Return `best_layout` for a plate at (origin, frame) of `shape`."""
    diameter, window, dome = shape
    pitch = _pitch_radius(diameter, window)
    reach_out = pitch + float(np.abs(shifts).max()) + MAP_SPACING_MM
    grid = square_grid(reach_out, MAP_SPACING_MM)
    grid = grid[np.abs(np.linalg.norm(grid, axis=1) - pitch) <= reach_out - pitch]
    reach = screw_reach(construct, origin, frame, grid, dome, thickness)
    seat = _dorsal_map(construct, origin - 2.5 * frame[:, 2], frame, reach_out + 4.0, reach=0.0)
    needed = screw_spec(thickness, margin).lengths[0] + margin
    patterns = _patterns(seat, np.zeros(2))
    return best_layout(grid, reach, patterns, holes, shifts, turns, needed, lifts)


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
    holes = hole_positions(diameter, window)
    shape = (diameter, window, dome_radius)
    layout = (thickness, screw_margin, holes)
    frame, origin = _sunk(construct, point, shape, thickness, flush_tolerance)
    ticks = np.arange(-SHIFT_MM, SHIFT_MM + 1e-9, MAP_SPACING_MM)
    shifts = np.array(list(itertools.product(ticks, ticks)))
    shifts = shifts[np.linalg.norm(shifts, axis=1) <= SHIFT_MM + 1e-9]
    lifts = flush_lifts(construct, origin, frame, shape, shifts)
    turns = np.radians(np.arange(0.0, 360.0, 2.0))
    best, _, _, _ = _layout(construct, origin, frame, shape, *layout, shifts, turns, lifts)
    # Move the plate in its own plane, keeping its tilt, and sink it flush there.
    origin = origin + frame[:, :2] @ shifts[best] + lifts[best] * frame[:, 2]
    fine = np.radians(np.arange(0.0, 360.0, 1.0))
    _, turn, bones, _ = _layout(construct, origin, frame, shape, *layout, np.zeros((1, 2)), fine)
    e1 = np.cos(turn) * frame[:, 0] + np.sin(turn) * frame[:, 1]
    frame = frame_from_normal(frame[:, 2], e1)
    origin = _flush(construct, origin, frame, shape, thickness, flush_tolerance)
    return Placement(
        origin=origin,
        frame=frame,
        screws={name: ScrewChoice() for name in _screw_names(bones)},
    )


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
    hole's bone is the one the layout puts it over."""
    construct.require(FOUR_CORNERS, "the dorsal spider plate")
    origin, frame = placement.origin, placement.frame
    holes_uv = hole_positions(diameter, window)
    shape = (diameter, window, dome_radius)
    _, _, bones, _ = _layout(
        construct,
        origin,
        frame,
        shape,
        thickness,
        screw_margin,
        holes_uv,
        np.zeros((1, 2)),
        np.zeros(1),
    )
    drop = dome_drop(np.linalg.norm(holes_uv, axis=1), dome_radius)
    holes = [
        Hole(
            name=name,
            head=origin + frame[:, :2] @ uv + (thickness - d) * frame[:, 2],
            axis=_hole_axis(frame, uv, dome_radius),
            cone_deg=CONE_DEG,
            holds=(bone,),
        )
        for name, bone, uv, d in zip(_screw_names(bones), bones, holes_uv, drop, strict=True)
    ]
    spec = screw_spec(thickness, screw_margin)
    block = tuple(dict.fromkeys(b for bone in FOUR_CORNERS for b in construct.fused_with(bone)))
    joints = [layer.mesh for layer in construct.moving_cartilage()]
    screws, final = fit_screws(
        construct.bones, holes, placement, spec, HEAD_DIAMETER, block, joints
    )
    outline = circle(0.5 * diameter - 1.0)
    for uv in holes_uv:
        outline = outline + circle(0.5 * diameter - _pitch_radius(diameter, window), tuple(uv))
    outline = outline - circle(0.5 * window)
    plate = placed(domed(slab(outline, 0.0, thickness), dome_radius), origin, frame)
    plate = drilled(plate, screws, NAME)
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
