"""Synthesise the distal radius and ulna of a wrist whose model has none usable.

MoBL-ARMS's radius and ulna (as myo-sim ships them) are 390-triangle open placeholders no
FE study can use. This module builds both bones from the carpus they carry, as implicit
solids sampled on a grid in the anatomical frame, extracted by marching cubes, smoothed
(Taubin) and decimated (`vsurgery.geometry.fields`):

- the radius: its distal end is the footprint of the proximal carpal row (scaphoid and
  lunate) with the radial styloid beyond the scaphoid, grown by a cortical wall; over the
  metaphysis it narrows into a shaft whose ulnar border runs straight on from the sigmoid
  notch while the radial border flares out to the styloid, and whose palmar cortex flares
  palmarly under the joint. The distal end is capped by the rim of the articular surface,
  a surface at the normal radial inclination (22 deg) and palmar tilt (11 deg): the dorsal
  lip stands more distal than the palmar one, the styloid highest. The scaphoid and lunate
  fossae are carved by those carpals grown by the joint gap (twice the cartilage
  thickness), so the articular surface follows the proximal scaphoid and lunate at
  exactly that gap; the sigmoid notch is carved by the ulnar head grown by the DRUJ gap, so
  it faces the head. Lister's tubercle is a ridge on the dorsal cortex;
- the ulna: a round shaft, a neck, and a rounded head (the seat) wider than the shaft,
  whose distal face (the pole) is carved by the lunate and triquetrum grown by the TFCC gap,
  with the ulnar styloid on its dorsal-ulnar side and the fovea, a pit at the styloid's
  base;
- both shafts end in a flat proximal cut `shaft_length_mm` proximal of the lunate fossa
  (the fixed boundary of the FE model).

Sizes (defaults in `ForearmShape`, mm and degrees) are those of an adult wrist in the
literature, each cited where it is set; the carpus decides the rest. The result is a model,
not a CT: say so wherever it is used.

The implicit solids here are written negative inside, as the distance-function literature
writes its primitives (Quilez), the opposite of `vsurgery.geometry`'s signed distances: a
bone's signed distance is turned over where it carves a solid (`_carving`), and the whole
field where it is extracted (`_extract`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.ndimage import gaussian_filter
from scipy.spatial import ConvexHull

from vsurgery.anatomy.frame import AnatomicalFrame
from vsurgery.anatomy.repair import keep_largest_piece
from vsurgery.errors import AnatomyError
from vsurgery.geometry.fields import banded_signed_distance, surface_from_field


@dataclass(frozen=True, kw_only=True)
class ForearmShape:
    """Sizes of the synthesised distal radius and ulna, mm and degrees.

    Sources: radiographic norms of the distal radius (radial inclination 22 deg, range 13
    to 30; palmar tilt 11 deg, 1 to 21; radial height 11 mm, 8 to 18: Goldfarb et al.,
    Radiology 219 (2001) 11-28); Lister's tubercle 2 to 6 mm high, mean 3, and 6 to 26 mm
    long, mean 13 (Clement et al., J Hand Surg Am 33 (2008) 1716-1719), 5.4 mm wide, its
    borders 10.4 and 23.0 mm proximal of the radial styloid's tip, its crest 46 % of the
    distal radius's width from the ulnar border (cadaver and CT study, "Anatomy of Lister's
    tubercle: implications for volar locked plating"); ulnar styloid 5.0 to 5.2 mm long
    and the ulnar head's seat 5.9 to 6.9 mm high (100 dry ulnae, Singapore Med J 52 (2011)
    673-676); a concave fovea is 0.8 mm deep or more (3D CT of 28 forearms, "Ulnar
    variance: its relationship to ulnar foveal morphology").
    """

    cartilage_mm: float = 0.8  # radiocarpal cartilage, each side (Faudot et al.)
    tfcc_gap_mm: float = 2.0  # ulnar head to lunate: the TFCC's articular disc
    # The disc thickens towards its ulnar periphery (Palmer and Werner, J Hand Surg Am 6
    # (1981) 153-162), where the triquetrum faces the head across it.
    tfcc_triquetrum_gap_mm: float = 2.5
    druj_gap_mm: float = 1.6  # ulnar head to sigmoid notch: two cartilage layers
    shaft_length_mm: float = 50.0  # lunate fossa floor to the proximal cut
    radial_inclination_deg: float = 22.0
    palmar_tilt_deg: float = 11.0
    rim_mm: float = 3.0  # rim of the articular surface above the lunate fossa floor
    styloid_mm: float = 3.0  # radial styloid beyond the scaphoid's radial edge
    wall_mm: float = 2.0  # cortical wall of the distal end beyond the proximal carpal row
    footprint_mm: float = 7.0  # depth of the scaphoid and lunate that the distal end holds
    radius_shaft_mm: tuple[float, float] = (16.0, 11.0)  # radial x dorsal-palmar width
    metaphysis_mm: float = 18.0  # length over which the distal end narrows to the shaft
    lister_height_mm: float = 3.0  # crest above the dorsal cortex (Clement et al. 2008)
    lister_length_mm: float = 12.6
    lister_width_mm: float = 5.4
    lister_from_styloid_mm: float = 10.4  # distal border, proximal of the styloid's tip
    lister_position: float = 0.46  # crest, fraction of the distal width from the ulnar border
    ulna_shaft_mm: float = 12.0  # diameter
    ulnar_head_mm: float = 17.0  # diameter
    ulnar_head_height_mm: float = 12.0  # pole to neck
    notch_depth_mm: float = 2.5  # how far the ulnar head reaches under the radius's edge
    ulnar_styloid_mm: float = 5.0  # length beyond the pole
    fovea_mm: float = 1.0  # depth of the fovea at the styloid's base
    spacing_mm: float = 0.5  # grid pitch
    target_edge_mm: float = 1.0  # mean edge of the surfaces (no edge over twice that)

    @property
    def radiocarpal_gap_mm(self) -> float:
        return 2.0 * self.cartilage_mm


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _smooth_max(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth maximum: rounds the edge where two solids are intersected by k mm."""
    h = np.clip(0.5 + 0.5 * (a - b) / k, 0.0, 1.0)
    return b + (a - b) * h + k * h * (1.0 - h)


def _smooth_min(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    return -_smooth_max(-a, -b, k)


def _rounded_rectangle(u: np.ndarray, v: np.ndarray, hu, hv, r) -> np.ndarray:
    """Signed distance in a cross-section to a rectangle of half sizes (hu, hv) with corner
    radius r, mm (exact)."""
    qu, qv = np.abs(u) - (hu - r), np.abs(v) - (hv - r)
    outside = np.hypot(np.maximum(qu, 0.0), np.maximum(qv, 0.0))
    return outside + np.minimum(np.maximum(qu, qv), 0.0) - r


def _round_cone(p: np.ndarray, base: np.ndarray, tip: np.ndarray, r0: float, r1: float):
    """Approximate signed distance to a cone with round ends from `base` (radius r0) to
    `tip` (radius r1), mm: the distance to the axis less the interpolated radius."""
    axis = tip - base
    t = np.clip((p - base) @ axis / (axis @ axis), 0.0, 1.0)
    closest = base + t[:, None] * axis
    return np.linalg.norm(p - closest, axis=1) - (r0 + (r1 - r0) * t)


@dataclass(frozen=True)
class _Grid:
    """A box of samples in the anatomical frame: local (distal, radial, dorsal) mm."""

    lo: np.ndarray
    shape: tuple[int, int, int]
    spacing: float

    @classmethod
    def around(cls, lo, hi, spacing: float) -> _Grid:
        lo = np.asarray(lo, dtype=np.float64) - 2 * spacing
        hi = np.asarray(hi, dtype=np.float64) + 2 * spacing
        shape = tuple(int(n) for n in np.ceil((hi - lo) / spacing) + 1)
        return cls(lo, shape, spacing)  # type: ignore[arg-type]

    def local_points(self) -> np.ndarray:
        axes = [self.lo[i] + self.spacing * np.arange(self.shape[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _carving(
    field: np.ndarray,
    points: np.ndarray,
    bones: Mapping[str, trimesh.Trimesh],
    gap: float,
    spacing: float,
    rounding: float = 0.75,
) -> np.ndarray:
    """Return `field` with every point within `gap` mm of (or inside) `bones` removed, the
    edges where the carved surface meets the solid's own rounded by about `rounding` mm.

    The rounding (a smooth maximum) only ever removes more, and only where the two surfaces
    come within `rounding` of each other: the carved surface keeps its gap. Only samples
    inside the solid (or within a sample of it) can change sign, so only they are
    measured; the distance is needed to just beyond the gap.
    """
    band = gap + 1.0
    field = field.copy()
    live = np.flatnonzero(field < spacing)
    lo, hi = points[live].min(axis=0) - band, points[live].max(axis=0) + band
    for mesh in bones.values():
        if np.any(mesh.bounds[0] > hi) or np.any(mesh.bounds[1] < lo):
            continue
        carved = gap + banded_signed_distance(mesh, points[live], band)
        field[live] = _smooth_max(field[live], carved, rounding)
    return field


def _extract(
    field: np.ndarray, grid: _Grid, frame: AnatomicalFrame, shape: ForearmShape, name: str
):
    local = surface_from_field(
        -field.reshape(grid.shape), grid.lo, grid.spacing, target_edge=shape.target_edge_mm
    )
    mesh = trimesh.Trimesh(frame.to_global(local.vertices), local.faces, process=False)
    mesh, _ = keep_largest_piece(mesh)
    if mesh.volume < 0:
        mesh.invert()
    if not mesh.is_volume:
        raise AnatomyError(f"synthesised {name} is not a closed surface; report this as a bug")
    return mesh


def _local(frame: AnatomicalFrame, meshes: Mapping[str, trimesh.Trimesh], names) -> np.ndarray:
    return np.vstack([frame.to_local(meshes[n].vertices) for n in names if n in meshes])


def _polygon_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Return the signed distance (n,) mm from points (n, 2) to a convex polygon (k, 2)
    whose corners run counter-clockwise, negative inside (exact)."""
    start, edge = polygon, np.roll(polygon, -1, axis=0) - polygon
    offset = points[:, None, :] - start[None]
    t = np.clip(np.einsum("nkd,kd->nk", offset, edge) / np.einsum("kd,kd->k", edge, edge), 0, 1)
    distance = np.linalg.norm(offset - t[..., None] * edge[None], axis=2).min(axis=1)
    inside = np.all(edge[None, :, 0] * offset[..., 1] - edge[None, :, 1] * offset[..., 0] >= 0, 1)
    return np.where(inside, -distance, distance)


def _ellipsoid(p: np.ndarray, centre: np.ndarray, semi_axes: np.ndarray) -> np.ndarray:
    """Approximate signed distance (n,) mm to an axis-aligned ellipsoid (Quilez's bound:
    exact on the surface, within a few percent near it)."""
    q = (p - centre) / semi_axes
    k0 = np.linalg.norm(q, axis=1)
    k1 = np.linalg.norm(q / semi_axes, axis=1)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-12)


def synthesise_ulna(
    carpals: Mapping[str, trimesh.Trimesh], frame: AnatomicalFrame, shape: ForearmShape
) -> tuple[trimesh.Trimesh, dict[str, np.ndarray]]:
    """Return the distal ulna (closed surface, mm, in the carpals' frame) and its landmark
    points (``ulnar_styloid``, ``head_centre``, ``fovea``)."""
    lunate = frame.to_local(carpals["lunate"].vertices)
    proximal = lunate[lunate[:, 0] < lunate[:, 0].min() + 6.0]
    head_r = shape.ulnar_head_mm / 2.0
    # The head sits under the lunate's ulnar edge, reaching notch_depth under the radius.
    b_edge = proximal[:, 1].min() - 0.5
    b_h = b_edge - head_r + shape.notch_depth_mm
    c_h = 0.5 * (proximal[:, 2].min() + proximal[:, 2].max())
    above = _local(frame, carpals, ("lunate", "triquetrum"))
    footprint = np.hypot(above[:, 1] - b_h, above[:, 2] - c_h) < head_r
    floor = above[footprint, 0].min() - shape.tfcc_gap_mm
    top = floor + 2.0  # the pole above its floor, before carving
    # The triquetrum sits higher than the lunate: the pole rises under it (where the TFCC's
    # meniscus homologue is), so that both bones face the head across the TFCC gap.
    triquetrum = frame.to_local(carpals["triquetrum"].vertices)
    low = triquetrum[np.argmin(triquetrum[:, 0])]
    rise_under_triquetrum = max(low[0] - shape.tfcc_triquetrum_gap_mm + 1.5 - top, 0.0)
    # The styloid stands on the dorsal-ulnar side of the head, pointing distally.
    side = np.array([0.0, -np.sqrt(0.5), np.sqrt(0.5)])
    base = np.array([top - 5.0, b_h, c_h]) + side * (head_r - 3.0)
    tip = np.array([top + shape.ulnar_styloid_mm - 0.5, b_h, c_h]) + side * (head_r - 2.2)

    lo = [floor - shape.shaft_length_mm, b_h - head_r - 2.0, c_h - head_r - 2.0]
    hi = [max(top + rise_under_triquetrum, tip[0]) + 2.0, b_h + head_r, c_h + head_r + 2.0]
    grid = _Grid.around(lo, hi, shape.spacing_mm)
    p = grid.local_points()
    t = floor - p[:, 0]  # proximal distance from the head's floor
    cut = t - shape.shaft_length_mm
    # The head: a rounded seat (an oblate spheroid, as wide as the head and as high as its
    # seat and pole) on a narrower shaft, joined by a fillet that makes the neck.
    half_height = shape.ulnar_head_height_mm / 2.0
    centre = np.array([top - half_height, b_h, c_h])
    head = _ellipsoid(p, centre, np.array([half_height, head_r, head_r]))
    lift = np.clip((p[:, 0] - centre[0]) / half_height, 0.0, 1.0)
    bump = np.exp(-((p[:, 1] - low[1]) ** 2 + (p[:, 2] - low[2]) ** 2) / (2 * 4.5**2))
    head = head - rise_under_triquetrum * lift * bump
    # The head bulges radially (its seat, in the sigmoid notch) more than the shaft.
    shaft = np.hypot(p[:, 1] - b_h + 1.5, p[:, 2] - c_h) - shape.ulna_shaft_mm / 2.0
    shaft = np.maximum(shaft, p[:, 0] - centre[0])
    body = np.maximum(_smooth_min(head, shaft, 4.0), cut)
    styloid = np.maximum(_round_cone(p, base, tip, 3.5, 2.0), cut)
    body = _smooth_min(body, styloid, 3.0)
    # The fovea: a pit at the styloid's base on the pole's side, where the TFCC inserts.
    fovea = np.array([top + 3.0 - shape.fovea_mm, b_h, c_h]) + side * (head_r - 6.5)
    body = _smooth_max(body, 3.0 - np.linalg.norm(p - fovea, axis=1), 1.5)
    world = frame.to_global(p)
    for bone, gap in (("lunate", shape.tfcc_gap_mm), ("triquetrum", shape.tfcc_triquetrum_gap_mm)):
        body = _carving(body, world, {bone: carpals[bone]}, gap, grid.spacing)
    others = {n: m for n, m in carpals.items() if n not in ("lunate", "triquetrum")}
    field = _carving(body, world, others, shape.tfcc_gap_mm, grid.spacing)
    mesh = _extract(field, grid, frame, shape, "ulna")
    points = {
        "ulnar_styloid": frame.to_global(tip[None] + [[2.0, 0.0, 0.0]])[0],
        "head_centre": frame.to_global(centre[None])[0],
        "fovea": frame.to_global(fovea[None] - [[3.0, 0.0, 0.0]])[0],
    }
    return mesh, points


def _dorsal_surface(body: np.ndarray, grid: _Grid, b: float) -> np.ndarray:
    """Return, for each distal level of the grid, the dorsal-most inside sample of `body`
    (flat field on `grid`) at radial position `b`, mm (NaN where the column is empty)."""
    column = body.reshape(grid.shape)[:, round((b - grid.lo[1]) / grid.spacing), :] < 0
    c = grid.lo[2] + grid.spacing * np.arange(grid.shape[2])
    last = grid.shape[2] - 1 - np.argmax(column[:, ::-1], axis=1)
    return np.where(column.any(axis=1), c[last], np.nan)


def synthesise_radius(
    carpals: Mapping[str, trimesh.Trimesh],
    frame: AnatomicalFrame,
    shape: ForearmShape,
    ulna: trimesh.Trimesh | None = None,
) -> tuple[trimesh.Trimesh, dict[str, np.ndarray]]:
    """Return the distal radius (closed surface, mm, in the carpals' frame) and its landmark
    points (``radial_styloid``, ``lunate_fossa``, ``scaphoid_fossa``, ``listers_tubercle``,
    ``dorsal_rim``)."""
    gap, wall = shape.radiocarpal_gap_mm, shape.wall_mm
    scaphoid = frame.to_local(carpals["scaphoid"].vertices)
    lunate = frame.to_local(carpals["lunate"].vertices)
    floor = min(scaphoid[:, 0].min(), lunate[:, 0].min()) - gap
    held = [x[x[:, 0] < x[:, 0].min() + shape.footprint_mm] for x in (scaphoid, lunate)]
    b_ulnar = held[1][:, 1].min() - 0.5
    b_tip = scaphoid[:, 1].max() + shape.styloid_mm
    # The distal end's outline: the footprint of the bones it holds and the styloid beyond
    # the scaphoid, grown by the wall; its ulnar edge is the sigmoid notch's plane.
    footprint = np.vstack(held)[:, 1:]
    footprint[:, 0] = np.maximum(footprint[:, 0], b_ulnar + wall)
    styloid = [b_tip - wall, held[0][:, 2].mean()]
    hull = ConvexHull(np.vstack([footprint, styloid]))
    outline = hull.points[hull.vertices]  # counter-clockwise
    c_palmar, c_dorsal = outline[:, 1].min() - wall, outline[:, 1].max() + wall
    c_e, hc_e = 0.5 * (c_palmar + c_dorsal), 0.5 * (c_dorsal - c_palmar)
    deepest = lunate[np.argmin(lunate[:, 0])]
    tan_ri = np.tan(np.radians(shape.radial_inclination_deg))
    tan_pt = np.tan(np.radians(shape.palmar_tilt_deg))

    def rim_level(b, c):
        """The rim of the articular surface, mm along distal: inclined radially, tilted
        palmarly (the dorsal lip more distal), falling away from the styloid's ridge
        towards its dorsal and palmar sides and rounded at its tip."""
        plane = floor + shape.rim_mm + tan_ri * (b - deepest[1]) + tan_pt * (c - deepest[2])
        toward_styloid = np.clip((b - deepest[1]) / (b_tip - deepest[1]), 0.0, 1.0)
        flank = 6.0 * toward_styloid**2 * ((c - c_e) / hc_e) ** 2
        tip = 2.0 * toward_styloid**2 - 1.5 * np.clip((b - (b_tip - 5.0)) / 5.0, 0, 1) ** 2
        return plane - flank + tip

    lo = [floor - shape.shaft_length_mm, b_ulnar, c_palmar]
    b_grid, c_grid = np.meshgrid(
        np.linspace(b_ulnar, b_tip, 61), np.linspace(c_palmar, c_dorsal, 61)
    )
    hi = [rim_level(b_grid, c_grid).max(), b_tip, c_dorsal + shape.lister_height_mm]
    grid = _Grid.around(lo, hi, shape.spacing_mm)
    a_axis, b_axis, c_axis = (
        grid.lo[i] + grid.spacing * np.arange(grid.shape[i]) for i in range(3)
    )
    bc = np.stack(np.meshgrid(b_axis, c_axis, indexing="ij"), axis=-1).reshape(-1, 2)
    end = (_polygon_distance(bc, outline) - wall).reshape(len(b_axis), len(c_axis))
    # Blurring a distance field keeps its straight stretches and rounds its corners (the
    # styloid's radial border, the dorsal-radial corner) to about the blur's width.
    end = gaussian_filter(end, 2.5 / grid.spacing, mode="nearest")
    # The shaft: its ulnar border turns from the notch a little radially (leaving the
    # interosseous space), its dorsal cortex runs on from the end's.
    hb_s, hc_s = shape.radius_shaft_mm[0] / 2.0, shape.radius_shaft_mm[1] / 2.0
    b_s, c_s = b_ulnar + 4.0 + hb_s, c_dorsal - 1.5 - hc_s
    shaft = _rounded_rectangle(
        b_axis[:, None] - b_s, c_axis[None, :] - c_s, hb_s, hc_s, 0.7 * min(hb_s, hc_s)
    )
    t = floor - a_axis  # proximal distance from the lunate fossa floor
    # The end keeps its outline over the sigmoid notch's height, then narrows.
    s = _smoothstep((t - 5.0) / shape.metaphysis_mm)[:, None, None]
    section = (1.0 - s) * end[None] + s * shaft[None]
    rim = rim_level(b_axis[:, None], c_axis[None, :])
    cap = (a_axis[:, None, None] - rim[None]) / np.sqrt(1 + tan_ri**2 + tan_pt**2)
    body = _smooth_max(section, cap, 2.0).reshape(-1)
    p = grid.local_points()
    body = np.maximum(body, t.repeat(len(b_axis) * len(c_axis)) - shape.shaft_length_mm)
    # Lister's tubercle: a ridge on the dorsal cortex, following the cortex's slope.
    inside_end = (end < 0)[:, :] & (b_axis[:, None] > b_tip - 4.0)
    a_tip = rim[inside_end].max()
    b_lister = b_ulnar + shape.lister_position * (b_tip - b_ulnar)
    a_lister = a_tip - shape.lister_from_styloid_mm - shape.lister_length_mm / 2.0
    cortex = _dorsal_surface(body, grid, b_lister)
    along = np.abs(a_axis - a_lister) <= shape.lister_length_mm / 2.0
    slope, c_cortex = np.polyfit(a_axis[along] - a_lister, cortex[along], 1)
    depth = shape.lister_height_mm + 1.0  # half its depth: a ridge rooted in the cortex
    crest = np.array([a_lister, b_lister, c_cortex + shape.lister_height_mm])
    sheared = p.copy()
    sheared[:, 2] -= slope * (p[:, 0] - a_lister)
    # Its length is that of the ridge's footing: the ellipsoid's ends are buried.
    semi = np.array([shape.lister_length_mm / 2.0 + 2.0, shape.lister_width_mm / 2.0, depth])
    ridge = _ellipsoid(sheared, crest - [0.0, 0.0, depth], semi)
    body = _smooth_min(body, ridge, 2.5)
    world = frame.to_global(p)
    field = _carving(body, world, carpals, gap, grid.spacing)
    if ulna is not None:
        field = _carving(field, world, {"ulna": ulna}, shape.druj_gap_mm, grid.spacing)
    mesh = _extract(field, grid, frame, shape, "radius")
    local = frame.to_local(mesh.vertices)
    radial = local[local[:, 0] > floor]
    # The dorsal lip of the lunate fossa: the most distal point dorsal of the fossa's floor
    # in the sagittal plane through it.
    sagittal = local[(np.abs(local[:, 1] - deepest[1]) < 1.0) & (local[:, 2] > deepest[2])]
    scaphoid_deepest = scaphoid[np.argmin(scaphoid[:, 0])]
    points = {
        "radial_styloid": radial[np.argmax(radial[:, 0] + 0.5 * radial[:, 1])],
        "lunate_fossa": np.array([floor, deepest[1], deepest[2]]),
        "scaphoid_fossa": scaphoid_deepest - [gap, 0.0, 0.0],
        "listers_tubercle": crest,
        "dorsal_rim": sagittal[np.argmax(sagittal[:, 0])],
    }
    return mesh, {k: frame.to_global(v[None])[0] for k, v in points.items()}


def synthesise_forearm(
    carpals: Mapping[str, trimesh.Trimesh],
    frame: AnatomicalFrame,
    shape: ForearmShape | None = None,
) -> tuple[dict[str, trimesh.Trimesh], dict[str, dict[str, np.ndarray]]]:
    """Return the synthesised ``radius`` and ``ulna`` surfaces (mm) under `carpals` and
    their landmark points by bone."""
    shape = shape or ForearmShape()
    missing = [n for n in ("scaphoid", "lunate", "triquetrum") if n not in carpals]
    if missing:
        raise AnatomyError(f"synthesising a distal forearm needs {', '.join(missing)}")
    ulna, ulna_points = synthesise_ulna(carpals, frame, shape)
    radius, radius_points = synthesise_radius(carpals, frame, shape, ulna)
    return {"radius": radius, "ulna": ulna}, {"radius": radius_points, "ulna": ulna_points}


def forearm_to_arrays(
    built: Mapping[str, trimesh.Trimesh], points: Mapping[str, Mapping[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """Return the synthesised bones and their landmark points as named arrays, to store
    them (the cache, the prebuilt data); `forearm_from_arrays` reads them."""
    arrays = {}
    for name, mesh in built.items():
        arrays[f"{name}/vertices"] = np.asarray(mesh.vertices)
        arrays[f"{name}/faces"] = np.asarray(mesh.faces)
        arrays.update({f"{name}/point/{k}": v for k, v in points[name].items()})
    return arrays


def forearm_from_arrays(
    arrays: Mapping[str, np.ndarray],
) -> tuple[dict[str, trimesh.Trimesh], dict[str, dict[str, np.ndarray]]]:
    """Return the radius and ulna (mm) and their landmark points stored by
    `forearm_to_arrays`."""
    built, points = {}, {}
    for name in ("radius", "ulna"):
        built[name] = trimesh.Trimesh(
            arrays[f"{name}/vertices"], arrays[f"{name}/faces"], process=False
        )
        prefix = f"{name}/point/"
        points[name] = {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
    return built, points


def measure_forearm(
    radius: trimesh.Trimesh,
    ulna: trimesh.Trimesh,
    frame: AnatomicalFrame,
    points: Mapping[str, Mapping[str, np.ndarray]],
) -> dict[str, float]:
    """Return the sizes and angles a surgeon checks on a distal radius and ulna, mm and
    degrees, measured on the surfaces as on radiographs (see the docs); `points` are the
    landmark points of `synthesise_forearm`."""
    r, u = frame.to_local(radius.vertices), frame.to_local(ulna.vertices)
    tip = r[np.argmax(r[:, 0])]  # the radial styloid's tip
    ulnar_side = r[r[:, 1] < r[:, 1].min() + 2.0]
    ulnar_corner = ulnar_side[np.argmax(ulnar_side[:, 0])]
    distal = r[r[:, 0] > tip[0] - 20.0]
    articular = r[r[:, 0] > tip[0] - 10.0]  # distal of Lister's tubercle
    shaft = r[r[:, 0] < r[:, 0].min() + 20.0]
    # Palmar tilt on the lateral view: the line from the palmar to the dorsal lip of the
    # lunate fossa, in the sagittal plane through its floor.
    fossa = frame.to_local(points["radius"]["lunate_fossa"][None])[0]
    sagittal = r[np.abs(r[:, 1] - fossa[1]) < 1.0]
    dorsal_lip = sagittal[sagittal[:, 2] > fossa[2]]
    dorsal_lip = dorsal_lip[np.argmax(dorsal_lip[:, 0])]
    palmar_lip = sagittal[sagittal[:, 2] < fossa[2]]
    palmar_lip = palmar_lip[np.argmax(palmar_lip[:, 0])]
    # Lister's tubercle: its crest above the chord of the dorsal cortex 6 mm to either side.
    crest = frame.to_local(points["radius"]["listers_tubercle"][None])[0]
    level = r[np.abs(r[:, 0] - crest[0]) < 1.0]

    def dorsal_cortex(offset: float) -> float:
        return float(level[np.abs(level[:, 1] - crest[1] - offset) < 0.5, 2].max())

    u_shaft = u[u[:, 0] < u[:, 0].min() + 20.0]
    centre = frame.to_local(points["ulna"]["head_centre"][None])[0, 1:]
    core = u[np.hypot(u[:, 1] - centre[0], u[:, 2] - centre[1]) < 4.0]  # the pole
    pole = core[:, 0].max()
    head = u[(u[:, 0] > pole - 12.0) & (u[:, 0] < pole - 4.0)]
    styloid = frame.to_local(points["ulna"]["ulnar_styloid"][None])[0]
    return {
        "radius_length_mm": float(np.ptp(r[:, 0])),
        "radius_distal_width_mm": float(np.ptp(distal[:, 1])),
        "radius_distal_depth_mm": float(np.ptp(articular[:, 2])),
        "radial_height_mm": float(tip[0] - ulnar_corner[0]),
        "radial_inclination_deg": float(
            np.degrees(np.arctan2(tip[0] - ulnar_corner[0], tip[1] - ulnar_corner[1]))
        ),
        "palmar_tilt_deg": float(
            np.degrees(np.arctan2(dorsal_lip[0] - palmar_lip[0], dorsal_lip[2] - palmar_lip[2]))
        ),
        "lister_height_mm": float(
            level[np.abs(level[:, 1] - crest[1]) < 0.5, 2].max()
            - 0.5 * (dorsal_cortex(-6.0) + dorsal_cortex(6.0))
        ),
        "radius_shaft_width_mm": float(np.ptp(shaft[:, 1])),
        "radius_shaft_depth_mm": float(np.ptp(shaft[:, 2])),
        "ulna_length_mm": float(np.ptp(u[:, 0])),
        "ulnar_head_diameter_mm": float(np.ptp(head[:, 1])),
        "ulna_shaft_diameter_mm": float(np.ptp(u_shaft[:, 1])),
        "ulnar_styloid_length_mm": float(styloid[0] - pole),
        "ulnar_variance_mm": float(pole - ulnar_corner[0]),
    }
