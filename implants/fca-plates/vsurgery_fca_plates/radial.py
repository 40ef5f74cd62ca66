"""The radial offset plate of the four-corner arthrodesis.

After the scaphoid is excised, the radial sides of the lunate and the capitate face the
empty scaphoid space: the radial approach puts a plate there (the reference study's radial
construct). The lunate's radial face lies ulnar of the capitate's, so the plate is not flat:
its lunate pad is offset toward the bone, below its capitate pad, and a short sloped bridge
joins them. Five locking screws run ulnarward, each across a fusion site into a second
bone: two from the lunate pad through the lunate into the triquetrum, three from the
capitate pad through the capitate into the hamate.

Dimensions (defaults; each is a parameter):
- pads 8.5 mm apart (centre to centre) along the plate, the lunate pad 6 mm long with two
  holes side by side, the capitate pad 10.5 mm long with three holes in a triangle, both
  11 mm wide: the radial faces of the lunate and of the capitate proximal to the trapezoid
  are each about 10 to 12 mm across on a model-sized wrist;
- offset 2.5 mm: the lunate's radial face lies 2 to 3 mm ulnar of the capitate's;
- thickness 1.6 mm, titanium grade 4, as low-profile hand plates;
- 2.4 mm variable-angle locking screws (`vsurgery_fca_plates.screws`) within 15 deg of each
  hole's axis. The holes are angled by design 15 deg from the plate's normal toward distal
  and palmar (60 deg from distal), as the triquetrum and the hamate lie ulnar, distal and
  palmar of the plated faces; the cone then reaches 0 to 30 deg from the normal. (The
  design angle was taken from the shipped wrist: directions to the triquetrum and hamate
  centroids measured 12 to 26 deg from the normal, 18 to 90 deg from distal.)

Placement (`place`): a height map of the bones seen from the radial side gives the radial
faces of the lunate and the capitate (where no other bone lies in front of them); the
plate's long axis runs from the one to the other, its normal is that of the plane fitted to
both faces, and it is centred between them. The capitate pad rests on the highest point of
the capitate under it; the lunate pad sits `offset` lower. Any bone of the two standing
above the plate's underside is burred away (a reamer the shape of the plate, 0.5 mm wider),
so the plate rests on both bones. The plate then slides (up to 4 mm along and 2 mm across
its axis) and turns (up to 30 deg about its normal) as little as it must to stand 0.5 mm
clear of the joints that keep moving (the radiocarpal joint proximally, the
capitate-trapezoid joint distally) and of the radius all through extension to 40 deg (the
checks' sweep, sampled every 2 deg, `vsurgery.surgery.checks.impingement`), resting on the
capitate again, with every screw holding there: at least 6 mm and 60 % of the shaft below
the plate in bone (`vsurgery.surgery.screws.screw_set.choose_screw_set`); failing the clearance,
a move that only keeps clear; failing the screws, the clear move whose screws hold best.
The holes' design angle is toward palmar on either side: on a left wrist the plate's e2
axis points dorsally, and the azimuth turns with it.
"""

from __future__ import annotations

import manifold3d
import numpy as np
import trimesh

from vsurgery.errors import SurgeryError
from vsurgery.geometry.collision import Collider, intersects, proximity
from vsurgery.geometry.heightmap import HeightMap, height_map, square_grid
from vsurgery.geometry.rays import bone_paths
from vsurgery.geometry.transforms import apply, frame_from_normal, rotation_about, tilted, unit
from vsurgery.surgery.checks.impingement import extension_axis
from vsurgery.surgery.screws.screw_set import Hole, blanks, choose_screw_set, fit_screws
from vsurgery.surgery.screws.trajectory import purchase
from vsurgery.surgery.state.implant import Implant, Placement, Reamer, ScrewChoice
from vsurgery_fca_plates.screws import (
    CIRCLE_SEGMENTS,
    CONE_DEG,
    HEAD_DIAMETER,
    drilled,
    fixation,
    placed,
    screw_spec,
    slab,
)

NAME = "radial-offset"
PLATED = ("lunate", "capitate")
#: Each pad's holes: (bones the screw holds, hole offsets (e1, e2) from the pad's centre).
PADS = {
    "lunate": (("lunate", "triquetrum"), ((0.0, -2.4), (0.0, 2.4))),
    "capitate": (("capitate", "hamate"), ((-0.5, -2.4), (-0.5, 2.4), (3.4, 0.0))),
}
#: The holes' design axis: tilted from the plate's normal toward distal and palmar (the
#: triquetrum and the hamate lie ulnar, distal and palmar of the lunate's and capitate's
#: radial faces): tilt and azimuth from e1 (distal) toward e2 (palmar), deg.
HOLE_TILT_DEG = 15.0
HOLE_AZIMUTH_DEG = 60.0
#: Distal-row bones that may lie in front of the radial faces (the radius lies proximal of
#: them and is left to the checks).
NEIGHBOURS = ("trapezoid", "trapezium", "scaphoid")
#: A pad's outline: the hull of discs this much wider than each screw head, mm.
RIM_MM = 0.8
SEAT_GAP_MM = 0.05
MAP_SPACING_MM = 0.5
#: How far the plate may slide along its axis to clear the joints that keep moving, mm,
#: and the clearance it seeks from them.
SLIDE_MM = 4.0
CLEARANCE_MM = 0.5
#: The bones outside the fusion the plate must keep clear of.
AVOID = ("radius", "ulna", "trapezoid", "trapezium", "scaphoid")
#: The extension the plate must clear the radius through, deg (the checks' sweep), and
#: the step it is sampled at: the plate moves under 0.4 mm a degree relative to the
#: radius, so that at a 2 deg step the clearance covers what lies between two samples.
EXTENSION_DEG = 40.0
SWEEP_STEP_DEG = 2.0
#: Clear moves whose screw sets are tried before the search settles for the best of the
#: first `FALLBACK_SETS` of them.
MAX_SCREW_SETS = 30
FALLBACK_SETS = 5


def _radial_map(construct, centre: np.ndarray, frame: np.ndarray, half: float) -> HeightMap:
    """Return the height map of the plated bones and their neighbours seen along -e3."""
    names = [b for b in (*PLATED, *NEIGHBOURS) if b in construct.bones]
    meshes = {b: construct.mesh(b, "the radial offset plate") for b in names}
    return height_map(meshes, centre, frame, square_grid(half, MAP_SPACING_MM))


def _faces(surface: HeightMap) -> dict[str, np.ndarray]:
    """Return each plated bone's radial face on the map: the points where it is in front."""
    faces = {}
    for bone in PLATED:
        faces[bone] = np.flatnonzero(surface.owner == surface.bones.index(bone))
        if not len(faces[bone]):
            raise SurgeryError(f"{NAME}: the {bone} shows no radial face (is the scaphoid out?)")
    return faces


def place(
    construct,
    offset: float,
    pad_spacing: float,
    thickness: float,
    screw_margin: float,
    ream_clearance: float,
) -> Placement:
    """Return the default placement (see the module's docstring)."""
    construct.require((*PLATED, "triquetrum", "hamate"), "the radial offset plate")
    centroids = {b: construct.landmarks(b).centroid for b in PLATED}
    middle = 0.5 * (centroids["lunate"] + centroids["capitate"])
    frame = frame_from_normal(construct.frame.radial, construct.frame.distal)
    centre = middle + 20.0 * frame[:, 2]
    for _ in range(3):  # the plane of both faces, seen along its own normal
        surface = _radial_map(construct, centre, frame, 16.0)
        faces = _faces(surface)
        points = surface.points()
        ends = {b: points[faces[b]].mean(axis=0) for b in PLATED}
        both = np.concatenate([faces[b] for b in PLATED])
        a = np.column_stack([np.ones(len(both)), surface.uv[both]])
        (_, du, dv), *_ = np.linalg.lstsq(a, surface.height[both], rcond=None)
        normal = unit(frame[:, 2] - du * frame[:, 0] - dv * frame[:, 1])
        frame = frame_from_normal(normal, ends["capitate"] - ends["lunate"])
        centre = 0.5 * (ends["lunate"] + ends["capitate"]) + 20.0 * normal
    origin = _rested(construct, centre, frame, pad_spacing)
    shape = (pad_spacing, offset, thickness)
    return _cleared(construct, origin, frame, shape, screw_spec(thickness, screw_margin))


def _grid(along: float, across: float, turn: float, steps: tuple[float, float, float]):
    """Return the moves (along mm, across mm, turn deg) of a grid, smallest first."""
    moves = [
        (a, b, t)
        for a in np.arange(-along, along + 1e-9, steps[0])
        for b in np.arange(-across, across + 1e-9, steps[1])
        for t in np.arange(-turn, turn + 1e-9, steps[2])
    ]
    return sorted(moves, key=lambda m: abs(m[0]) + abs(m[1]) + abs(m[2]) / 10.0)


#: The moves tried to clear the plate: a coarse grid, then a fine one about its best.
COARSE = (SLIDE_MM, 2.0, 30.0, (1.0, 1.0, 10.0))
FINE = (1.0, 1.0, 6.0, (0.25, 0.5, 2.0))


def _cleared(construct, origin, frame, shape, spec) -> Placement:
    """Return the placement of the plate slid along and across its axis and turned about
    its normal (`COARSE`, then `FINE` about the best), rested on the capitate again: the
    smallest move that keeps the plate `CLEARANCE_MM` from the joints that keep moving
    (the radiocarpal joint proximally, the trapezoid distally) and from the radius all
    through the extension sweep, and where every screw holds (`choose_screw_set`);
    failing that, of the clear moves the one whose screws hold best, and failing that the
    clearest move."""
    pad_spacing, offset, thickness = shape
    solid = placed(plate_solid(pad_spacing, offset, 0.0, thickness), origin, frame)
    # The plate grown by the clearance: clear when it touches nothing (a collision query,
    # much cheaper than a distance).
    grown = placed(
        plate_solid(pad_spacing, offset, -CLEARANCE_MM, thickness + CLEARANCE_MM, CLEARANCE_MM),
        origin,
        frame,
    )
    # Only the parts of the obstacles within reach of any move matter: crop them to the
    # ball the grown plate sweeps (the radius has some 20 000 faces, a few hundred of them
    # near the plate), and query them as one surface (one hierarchy: a move is clear when
    # it touches none of them).
    centre = grown.bounds.mean(axis=0)
    reach = 0.5 * float(np.linalg.norm(np.ptp(grown.bounds, axis=0))) + SLIDE_MM + 1.0
    parts = []
    for mesh in _obstacles(construct):
        near = np.linalg.norm(mesh.triangles_center - centre, axis=1) <= reach
        if near.any():
            parts.append(mesh.submesh([np.flatnonzero(near)], append=True))
    obstacle = Collider(trimesh.util.concatenate(parts)) if parts else None
    search = _Search(
        construct, origin, frame, shape, spec, Collider.of(solid), Collider.of(grown), obstacle
    )
    move, placement = search.first(_grid(*COARSE))
    if not search.accepted:
        fine = []
        for along, across, turn in _grid(*FINE):
            step = rotation_about(move[:3, :3] @ frame[:, 2], turn, apply(move, origin[None])[0])
            step[:3, 3] += along * (move[:3, :3] @ frame[:, 0]) + across * (
                move[:3, :3] @ frame[:, 1]
            )
            fine.append(step @ move)
        _, placement = search.first([move, *fine])
    return placement


class _Search:
    """The moves of one plate tried in order (`first`): where the plate, rested on the
    capitate, keeps clear of the obstacles and of the radius all through the extension
    sweep, and whether its screws hold there."""

    def __init__(self, construct, origin, frame, shape, spec, plate, grown, obstacle):
        self.construct, self.origin, self.frame = construct, origin, frame
        self.shape, self.spec = shape, spec
        self.plate, self.grown, self.obstacle = plate, grown, obstacle
        self.fixation = fixation(construct, PLATED)
        radius = construct.bones.get("radius")
        self.radius = None if radius is None else Collider.of(radius)
        self.sweep = _sweep(construct)
        self.accepted = False

    def touches(self, solid: Collider, move: np.ndarray) -> bool:
        """Whether `solid` (the plate or the plate grown by the clearance) moved by `move`
        (4, 4) touches an obstacle, or the radius at any sampled degree of extension."""
        if self.obstacle is not None and intersects(solid, self.obstacle, move):
            return True
        return self.radius is not None and any(
            intersects(solid, self.radius, turn @ move) for turn in self.sweep
        )

    def clearance(self, move: np.ndarray) -> float:
        """The least distance (mm) of the plate moved by `move` from the obstacles and
        from the radius through the sweep."""
        distances = [np.inf]
        if self.obstacle is not None:
            distances.append(proximity(self.plate, self.obstacle, move).distance)
        if self.radius is not None:
            distances += [
                proximity(self.plate, self.radius, t @ move).distance for t in self.sweep
            ]
        return float(min(distances))

    def rested(self, move: np.ndarray) -> tuple[np.ndarray, Placement]:
        """Return the plate moved by `move` (4, 4) and then rested on the capitate: the
        whole motion (4, 4) and its placement."""
        pad_spacing = self.shape[0]
        frame = move[:3, :3] @ self.frame
        moved = apply(move, self.origin[None])[0]
        origin = _rested(self.construct, moved, frame, pad_spacing)
        motion = move.copy()
        motion[:3, 3] += origin - moved
        screws = {name: ScrewChoice() for name, *_ in _hole_table(pad_spacing)}
        return motion, Placement(origin=origin, frame=frame, screws=screws)

    def screw_set(self, placement: Placement, only_holding: bool):
        """Return the screw set of the plate at `placement` (None: not every screw holds,
        with `only_holding`; or no set at all)."""
        holes = _holes(self.construct, placement.origin, placement.frame, *self.shape)
        block, joints = self.fixation
        fit = (self.construct.bones, holes, placement, self.spec, HEAD_DIAMETER, block, joints)
        try:
            return choose_screw_set(*fit, only_holding=only_holding)
        except SurgeryError:
            return None

    def first(self, moves) -> tuple[np.ndarray, Placement]:
        """Return (motion (4, 4), placement) of the first of `moves` ((along, across,
        turn) about the plate's frame, or transforms), those whose holes' axes hold the
        most bones first (`_ranked`), that rested keeps `CLEARANCE_MM` from every obstacle
        and the sweep and whose screws all hold; else of those that keep clear without the
        clearance; else (`accepted` stays False) of the clear ones tried the one whose
        screws hold best; else the clearest."""
        candidates = self._ranked(moves)
        tried: list[tuple[np.ndarray, Placement]] = []
        for solid in (self.grown, self.plate):
            for move in candidates:
                if len(tried) == MAX_SCREW_SETS:
                    break
                if self.touches(solid, move):
                    continue
                motion, placement = self.rested(move)
                if self.touches(solid, motion):
                    continue
                tried.append((motion, placement))
                if self.screw_set(placement, only_holding=True) is not None:
                    self.accepted = True
                    return motion, placement
        sets = [(self.screw_set(p, only_holding=False), m, p) for m, p in tried[:FALLBACK_SETS]]
        ranked = [((s.holding, s.in_bone), i) for i, (s, _, _) in enumerate(sets) if s]
        if ranked:  # clear, but no move lets every screw hold: the one that holds best
            _, motion, placement = sets[max(ranked)[1]]
            return motion, placement
        # None is clear: the clearest.
        clearest = max(candidates[:FALLBACK_SETS], key=self.clearance)
        return self.rested(clearest)

    def _ranked(self, moves) -> list[np.ndarray]:
        """Return `moves` as transforms, those whose holes' nominal axes hold the most
        bones first (a move whose axes leave their bones is a last resort: the cones give
        the screws room, but less), each group in the order given."""
        transforms = _transforms(self.origin, self.frame, moves)
        holes = _holes(self.construct, self.origin, self.frame, *self.shape)
        heads = np.vstack([apply(m, np.array([h.head for h in holes])) for m in transforms])
        axes = np.vstack([np.array([h.axis for h in holes]) @ m[:3, :3].T for m in transforms])
        paths = bone_paths(self.construct.bones, heads, axes)
        held = (
            np.array(
                [
                    purchase(path, holes[i % len(holes)].holds, self.spec.max_gap).valid
                    for i, path in enumerate(paths)
                ]
            )
            .reshape(len(transforms), len(holes))
            .sum(axis=1)
        )
        return [transforms[i] for i in np.argsort(-held, kind="stable")]


def _transforms(origin, frame, moves) -> list[np.ndarray]:
    """Return `moves` ((along, across, turn) about the plate's frame at `origin`, or
    transforms) as transforms (4, 4)."""
    transforms = []
    for move in moves:
        if isinstance(move, tuple):
            along, across, turn = move
            move = rotation_about(frame[:, 2], turn, origin)
            move[:3, 3] += along * frame[:, 0] + across * frame[:, 1]
        transforms.append(move)
    return transforms


def _holes(construct, origin, frame, pad_spacing: float, offset: float, thickness: float):
    """Return the plate's holes where it is placed (their axes toward palmar, whichever
    side the wrist is: the plate's e2 is palmar on a right wrist, dorsal on a left)."""
    palmar = 1.0 if frame[:, 1] @ construct.frame.palmar > 0.0 else -1.0
    axis = tilted(-frame[:, 2], HOLE_TILT_DEG, palmar * HOLE_AZIMUTH_DEG, frame[:, 0])
    holes = []
    for name, pad, holds, centre in _hole_table(pad_spacing):
        drop = offset if pad == "lunate" else 0.0
        head = origin + frame[:, :2] @ centre + (thickness - drop) * frame[:, 2]
        holes.append(Hole(name=name, head=head, axis=axis, cone_deg=CONE_DEG, holds=holds))
    return holes


def _rested(construct, centre: np.ndarray, frame: np.ndarray, pad_spacing: float) -> np.ndarray:
    """Return the origin of the plate's underside when its capitate pad rests on the
    highest point of the capitate under it, for a plate centred over `centre`."""
    surface = _radial_map(construct, centre, frame, 16.0)
    heights = np.where(surface.owner == surface.bones.index("capitate"), surface.height, -np.inf)
    under = _inside(_pad_outline("capitate", pad_spacing), surface.uv)
    if not np.isfinite(heights[under]).any():
        raise SurgeryError(f"{NAME}: the capitate pad has no capitate under it")
    return centre + (float(heights[under].max()) + SEAT_GAP_MM) * frame[:, 2]


def _obstacles(construct):
    """Return what the plate must keep clear of where it lies: the bones outside the fused
    block near it and the cartilage of joints that keep moving."""
    block = {b for bone in PLATED for b in construct.fused_with(bone)}
    bones = [m for b, m in construct.bones.items() if b not in block and b in AVOID]
    layers = [layer.mesh for layer in construct.moving_cartilage()]
    return [*bones, *layers]


def _sweep(construct) -> list[np.ndarray]:
    """Return the rigid motions (4, 4) of the fused carpus at each sampled degree of
    extension up to `EXTENSION_DEG`, about the radiolunate joint
    (`vsurgery.surgery.checks.impingement`): the plate, moved by each, must not meet the radius.
    None to sample when there is no radiolunate joint."""
    found = extension_axis(construct)
    if found is None:
        return []
    pivot, axis = found
    return [
        rotation_about(axis, angle, pivot)
        for angle in np.arange(SWEEP_STEP_DEG, EXTENSION_DEG + 1e-9, SWEEP_STEP_DEG)
    ]


def _hole_table(pad_spacing: float) -> list[tuple[str, str, tuple[str, ...], np.ndarray]]:
    """Return per hole: (name, pad, bones held, centre (e1, e2) mm)."""
    table = []
    for pad, (holds, offsets) in PADS.items():
        sign = -1.0 if pad == "lunate" else 1.0
        for index, (de1, de2) in enumerate(offsets, start=1):
            centre = np.array([sign * 0.5 * pad_spacing + de1, de2])
            table.append((f"{pad}-{index}", pad, holds, centre))
    return table


def _pad_outline(pad: str, pad_spacing: float) -> manifold3d.CrossSection:
    radius = 0.5 * HEAD_DIAMETER + RIM_MM
    discs = [
        manifold3d.CrossSection.circle(radius, CIRCLE_SEGMENTS).translate(tuple(centre))
        for _, name, _, centre in _hole_table(pad_spacing)
        if name == pad
    ]
    return manifold3d.CrossSection.batch_hull(discs)


def _inside(outline: manifold3d.CrossSection, uv: np.ndarray) -> np.ndarray:
    """Return which points (n, 2) lie inside `outline`."""
    from matplotlib.path import Path

    inside = np.zeros(len(uv), dtype=bool)
    for polygon in outline.to_polygons():
        inside |= Path(np.asarray(polygon)).contains_points(uv)
    return inside


def plate_solid(
    pad_spacing: float, offset: float, bottom: float, top: float, grow: float = 0.0
) -> manifold3d.Manifold:
    """Return the plate's shape in its own frame: the capitate pad between heights
    `bottom` and `top` (mm), the lunate pad `offset` lower, and the sloped bridge between
    them; `grow` widens the outline (a reamer's clearance)."""
    lunate = _pad_outline("lunate", pad_spacing)
    capitate = _pad_outline("capitate", pad_spacing)
    # The bridge joins a 1 mm strip at the facing end of each pad: its slope is the offset,
    # the same for a widened outline (so a reamer's bridge runs under the plate's).
    strip = manifold3d.CrossSection.square([1.0, 40.0], True)
    ends = (_end(lunate, +1) - 0.5, _end(capitate, -1) + 0.5)
    lunate = lunate.offset(grow, manifold3d.JoinType.Round)
    capitate = capitate.offset(grow, manifold3d.JoinType.Round)
    lunate_end = lunate ^ strip.translate((ends[0], 0.0))
    capitate_end = capitate ^ strip.translate((ends[1], 0.0))
    parts = [
        slab(lunate, bottom - offset, top - offset),
        slab(capitate, bottom, top),
        manifold3d.Manifold.batch_hull(
            [slab(lunate_end, bottom - offset, top - offset), slab(capitate_end, bottom, top)]
        ),
    ]
    return manifold3d.Manifold.batch_boolean(parts, manifold3d.OpType.Add)


def _end(outline: manifold3d.CrossSection, side: int) -> float:
    (x0, _), (x1, _) = np.asarray(outline.bounds()).reshape(2, 2)
    return x1 if side > 0 else x0


def build(
    construct,
    placement: Placement,
    offset: float,
    pad_spacing: float,
    thickness: float,
    screw_margin: float,
    ream_clearance: float,
) -> Implant:
    """Return the plate at `placement`, its five screws and the burr that seats it."""
    construct.require((*PLATED, "triquetrum", "hamate"), "the radial offset plate")
    origin, frame = placement.origin, placement.frame
    holes = _holes(construct, origin, frame, pad_spacing, offset, thickness)
    spec = screw_spec(thickness, screw_margin)
    block, joints = fixation(construct, PLATED)
    screws, final = fit_screws(
        construct.bones, holes, placement, spec, HEAD_DIAMETER, block, joints
    )
    drills = (*screws, *blanks(holes, final, spec, HEAD_DIAMETER))
    plate = drilled(
        placed(plate_solid(pad_spacing, offset, 0.0, thickness), origin, frame), drills, NAME
    )
    burr = plate_solid(pad_spacing, offset, -SEAT_GAP_MM, thickness + 20.0, ream_clearance)
    return Implant(
        family=NAME,
        placement=final,
        plate=plate,
        screws=screws,
        reamers=(Reamer(placed(burr, origin, frame), PLATED),),
        seat_bones=PLATED,
    )
