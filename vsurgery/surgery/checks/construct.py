"""Check a construct: every placement against the bones, joints and other implants.

`check_construct` returns a `CheckTable` of rows (check, subject, value, limit, status).
A ``fail`` is a hard failure (a plate inside bone, a screw through the far cortex or into a
joint that stays mobile, a screw out of its hole's cone): `CheckTable.raise_for_failures`
raises `CheckFailed` naming them. A ``warn`` is reported and allowed (a short purchase, a
plate that stands off the bone, impingement in extension). ``info`` rows give context.

Distances and overlaps come from python-fcl (`vsurgery.geometry.collision`) on the
surfaces after surgery; screw purchase and far-cortex distances from exact ray crossings
(`vsurgery.geometry.rays`) of the bones' pre-operative surfaces where they are now
(the drill holes would hide the bone a screw sits in). Every quantity is geometric, so the
table does not change under a rigid motion of the whole construct.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import trimesh

from vsurgery.errors import SurgeryError
from vsurgery.geometry.collision import (
    Collider,
    intersects,
    penetration_depth,
    proximity,
)
from vsurgery.geometry.heightmap import height_map, square_grid
from vsurgery.geometry.rays import bone_paths
from vsurgery.plugins.types import Parameter
from vsurgery.surgery.checks.impingement import sweep_extension
from vsurgery.surgery.screws.trajectory import purchase
from vsurgery.surgery.state.cartilage import overlap_fractions
from vsurgery.surgery.state.construct import Construct
from vsurgery.surgery.state.implant import FLUSH_CLOSING_MM, Implant

PASS, WARN, FAIL, INFO = "pass", "warn", "fail", "info"
#: Spacing of the height maps that measure a plate's protrusion, mm.
PROTRUSION_GRID_MM = 0.5
#: Bone deeper than this under a plate's outer surface is not bone the plate rests on, mm.
UNDER_PLATE_MM = 6.0


@dataclass(frozen=True)
class Check:
    """One row of the check table: `value` in `unit` against `limit`, with its `status`
    (pass, warn, fail, info) and a `note` saying what it means when it is not a pass."""

    check: str
    subject: str
    value: float | str | None
    unit: str
    limit: str
    status: str
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Return the row as plain data."""
        value = round(self.value, 3) if isinstance(self.value, float) else self.value
        return {f.name: getattr(self, f.name) for f in fields(self)} | {"value": value}


@dataclass(frozen=True)
class CheckTable:
    """The checks of one construct, in order."""

    rows: tuple[Check, ...]

    @property
    def failures(self) -> tuple[Check, ...]:
        """The hard failures."""
        return tuple(r for r in self.rows if r.status == FAIL)

    @property
    def warnings(self) -> tuple[Check, ...]:
        """The soft failures."""
        return tuple(r for r in self.rows if r.status == WARN)

    def raise_for_failures(self) -> None:
        """Raise `CheckFailed` if any check failed hard."""
        if self.failures:
            raise CheckFailed(self)

    def format(self) -> str:
        """Return the table as aligned text, one row per check."""
        header = ("check", "subject", "value", "limit", "status")
        body = [
            (r.check, r.subject, _shown(r.value, r.unit), r.limit, r.status.upper())
            for r in self.rows
        ]
        widths = [max(len(row[i]) for row in [header, *body]) for i in range(len(header))]
        lines = ["  ".join(c.ljust(w) for c, w in zip(header, widths, strict=True)).rstrip()]
        lines.append("  ".join("-" * w for w in widths))
        for row, check in zip(body, self.rows, strict=True):
            line = "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip()
            lines.append(
                line + (f"  ({check.note})" if check.note and check.status != PASS else "")
            )
        counts = {s: sum(r.status == s for r in self.rows) for s in (PASS, WARN, FAIL, INFO)}
        lines.append(
            f"{counts[PASS]} passed, {counts[WARN]} warnings, {counts[FAIL]} failed, "
            f"{counts[INFO]} for information"
        )
        return "\n".join(lines)

    def to_dict(self) -> list[dict[str, Any]]:
        """Return the rows as plain data."""
        return [r.to_dict() for r in self.rows]


def _shown(value, unit: str) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.2f} {unit}".strip()
    return f"{value} {unit}".strip() if unit and unit != "-" else str(value)


class CheckFailed(SurgeryError):
    """A construct failed hard checks; `table` holds every row."""

    def __init__(self, table: CheckTable) -> None:
        self.table = table
        shown = "; ".join(
            f"{r.check} {r.subject}: {_shown(r.value, r.unit)} (limit {r.limit})"
            + (f", {r.note}" if r.note else "")
            for r in table.failures[:3]
        )
        more = len(table.failures) - 3
        super().__init__(
            f"{len(table.failures)} hard check(s) failed: {shown}"
            + (f"; and {more} more" if more > 0 else "")
        )


@dataclass(frozen=True)
class CheckSettings:
    """Limits of the checks (mm, degrees).

    interference : deepest plate-bone overlap accepted (mesh resolution), and how far a
        screw's head may lie from its hole's seat.
    standoff : the plate may stand this far off a bone it rests on before a warning.
    screw_clearance : screws closer than this draw a warning (touching ones fail).
    min_purchase : a screw with less of its shaft in bone draws a warning.
    min_shaft_share : so does one with a smaller share of its shaft below the plate in
        bone (a long screw through a gap under the plate).
    tip_margin : a tip closer than this to the far cortex draws a warning (past it fails).
    closing : the bone surface a plate's protrusion is measured against is closed by a
        disc of this radius (joint lines and the pit where bones meet filled in).
    cartilage_overlap : share of a layer's area over which it may overlap the facing one.
    impingement_max_deg, impingement_step_deg : the extension sweep.
    """

    interference: float = 0.1
    standoff: float = 1.0
    screw_clearance: float = 0.5
    min_purchase: float = 6.0
    min_shaft_share: float = 0.6
    tip_margin: float = 0.5
    closing: float = FLUSH_CLOSING_MM
    cartilage_overlap: float = 0.05
    impingement_max_deg: float = 40.0
    impingement_step_deg: float = 1.0

    def __post_init__(self) -> None:
        for parameter in self.parameters():
            parameter.check(getattr(self, parameter.name), "checks")

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """Return the limits declared as `Parameter`s: numbers, lengths in mm from 0 up
        unless `LIMITS` says otherwise (a plan's ``[checks]`` table is checked against
        them)."""
        declared = []
        for f in fields(cls):
            unit, minimum, maximum = LIMITS.get(f.name, ("mm", 0.0, None))
            declared.append(
                Parameter(
                    name=f.name, default=f.default, unit=unit, minimum=minimum, maximum=maximum
                )
            )
        return tuple(declared)

    @classmethod
    def from_dict(cls, table: Mapping[str, Any]) -> CheckSettings:
        """Return settings from a plan's ``[checks]`` table (unknown keys refused)."""
        Parameter(name="checks", type=dict, fields=cls.parameters()).check(dict(table), "plan")
        return cls(**{k: float(v) for k, v in table.items()})


#: The unit and bounds (inclusive) of the limits that are not lengths from 0 mm up: a sweep
#: into negative extension would check nothing, and one of step 0 would never end.
LIMITS: dict[str, tuple[str, float, float | None]] = {
    "cartilage_overlap": ("-", 0.0, 1.0),
    "min_shaft_share": ("-", 0.0, 1.0),
    "impingement_max_deg": ("deg", 0.0, 90.0),
    "impingement_step_deg": ("deg", 0.01, 10.0),
}


def check_construct(construct: Construct, settings: CheckSettings | None = None) -> CheckTable:
    """Return every check of `construct`: per implant the plate against bones and joints,
    its protrusion and each screw; screw-to-screw clearance; the extension sweep; the
    cartilage left between fused bones or overlapping across a joint; and the ligaments a
    straight spring would run through bone."""
    settings = settings or CheckSettings()
    rows: list[Check] = []
    for implant in construct.implants:
        rows += plate_checks(construct, implant, settings)
        rows += screw_checks(construct, implant, settings)
    rows += clearance_checks(construct, settings)
    rows += impingement_checks(construct, settings)
    rows += cartilage_checks(construct, settings)
    rows += ligament_checks(construct)
    return CheckTable(tuple(rows))


# -- plate --------------------------------------------------------------------------------
def _near(meshes: Mapping[str, trimesh.Trimesh], bounds: np.ndarray, reach: float):
    lo, hi = bounds[0] - reach, bounds[1] + reach
    return {
        name: mesh
        for name, mesh in meshes.items()
        if np.all(mesh.bounds[0] <= hi) and np.all(mesh.bounds[1] >= lo)
    }


def plate_checks(construct: Construct, implant: Implant, s: CheckSettings) -> list[Check]:
    """Return the plate's interference with every bone and joint near it, its standoff
    from the bones it rests on, and its protrusion above the original bone surface."""
    name = implant.family
    plate = Collider.of(implant.plate, f"{name} plate")
    rows = []
    for bone, mesh in _near(construct.bones, implant.plate.bounds, 1.0).items():
        target = Collider.of(mesh, bone)
        depth = penetration_depth(plate, target)
        seat = bone in implant.seat_bones
        if not seat and depth == 0.0:
            continue
        rows.append(
            Check(
                "plate-bone interference",
                f"{name} / {bone}",
                depth,
                "mm",
                f"<= {s.interference:g}",
                FAIL if depth > s.interference else PASS,
                "plate inside bone" + ("" if seat else f": the plate does not rest on the {bone}"),
            )
        )
        if seat:
            gap = proximity(plate, target).distance
            rows.append(
                Check(
                    "plate standoff",
                    f"{name} / {bone}",
                    gap,
                    "mm",
                    f"<= {s.standoff:g}",
                    WARN if gap > s.standoff else PASS,
                    "the plate stands off the bone it is screwed to",
                )
            )
    for layer in construct.moving_cartilage():
        if _near({"layer": layer.mesh}, implant.plate.bounds, 0.0) and intersects(
            plate, Collider.of(layer.mesh)
        ):
            rows.append(
                Check(
                    "plate in a joint",
                    f"{name} / {layer.joint} cartilage on the {layer.bone}",
                    "touches",
                    "",
                    "no contact",
                    FAIL,
                    "the plate lies on cartilage of a joint that keeps moving",
                )
            )
    height, overhang = protrusion(construct, implant, s.closing)
    flush = implant.flush_tolerance
    rows.append(
        Check(
            "plate protrusion",
            name,
            height,
            "mm",
            f"<= {flush:g}" if flush is not None else "-",
            INFO if flush is None else FAIL if height > flush else PASS,
            "above the original bone surface" + ("" if flush is not None else " (not flush)"),
        )
    )
    rows.append(
        Check(
            "plate overhang",
            name,
            100.0 * overhang,
            "%",
            "<= 5",
            WARN if overhang > 0.05 else PASS,
            "share of the plate's outer surface with no bone beneath it",
        )
    )
    return rows


def protrusion(construct: Construct, implant: Implant, closing: float) -> tuple[float, float]:
    """Return how far (mm) the plate's outer surface stands above the original (pre-
    operative) bone surface beneath it, along the plate normal, and the share of the plate
    with no bone beneath it (none within `UNDER_PLATE_MM`).

    Both surfaces are height maps on a grid over the plate (`vsurgery.geometry.heightmap`);
    the bone surface is closed by a disc of `closing` mm, so that a plate over the cleft
    between two bones is measured against the bone surface on either side of it.
    """
    placement = implant.placement
    # The plate's reach about its origin, not its bounding box: the same however it lies.
    size = 2.0 * float(np.linalg.norm(implant.plate.vertices - placement.origin, axis=1).max())
    grid = square_grid(0.5 * size + 1.0, PROTRUSION_GRID_MM)
    plate = height_map({"plate": implant.plate}, placement.origin, placement.frame, grid)
    over = grid[plate.hit]
    if not len(over):
        return 0.0, 0.0
    bones = height_map(
        {b: construct.original(b) for b in construct.bones},
        placement.origin,
        placement.frame,
        square_grid(0.5 * size + 1.0 + 2.0 * closing, PROTRUSION_GRID_MM),
    )
    envelope = bones.closed(closing, over)
    top = plate.height[plate.hit]
    # Bone far below the plate is not what it rests on: the plate overhangs there.
    covered = np.isfinite(envelope) & (envelope >= top - UNDER_PLATE_MM)
    if not covered.any():
        return float("inf"), 1.0
    heights = top[covered] - envelope[covered]
    return max(float(heights.max()), 0.0), float(1.0 - covered.mean())


# -- screws -------------------------------------------------------------------------------
def screw_checks(construct: Construct, implant: Implant, s: CheckSettings) -> list[Check]:
    """Return per screw: angulation within the cone, seat in the plate, the bones it holds,
    purchase, distance from tip to far cortex, and contact with anything it must not
    touch; and each hole the placement leaves empty."""
    rows: list[Check] = [
        Check(
            "screw hole left empty",
            f"{implant.family} / {name}",
            "empty",
            "",
            "",
            INFO,
            "no screw: the plan leaves it empty, or no direction in its cone would hold "
            "while its bone keeps another screw that does",
        )
        for name in implant.placement.empty_holes
    ]
    originals = {
        b: construct.original(b)
        for b in _near(construct.bones, _bounds(s.solid() for s in implant.screws), 1.0)
    }
    heads = np.array([screw.head for screw in implant.screws])
    axes = np.array([screw.axis for screw in implant.screws])
    paths = bone_paths(originals, heads, axes)
    for screw, path in zip(implant.screws, paths, strict=True):
        subject = f"{implant.family} / {screw.name}"
        solid = screw.solid()
        collider = Collider.of(solid)
        rows.append(
            Check(
                "screw angulation",
                subject,
                screw.angulation_deg,
                "deg",
                f"<= {screw.cone_deg:g}",
                FAIL if screw.angulation_deg > screw.cone_deg + 1e-6 else PASS,
                "outside the hole's cone: the locking head cannot engage",
            )
        )
        # The placement seats each head in its hole (the plate is drilled by the screws as
        # placed), so the fit is the placement's, not the tessellation's of a boolean.
        fit = screw.seat_offset
        rows.append(
            Check(
                "screw-plate fit",
                subject,
                fit,
                "mm",
                f"<= {s.interference:g}",
                FAIL if fit > s.interference else PASS,
                "the head is not seated in its hole",
            )
        )
        shaft = [
            (c.bone, max(c.enter, screw.head_height), min(c.exit, screw.length))
            for c in path
            if c.exit > screw.head_height and c.enter < screw.length
        ]
        crossed = tuple(dict.fromkeys(bone for bone, _, _ in shaft))
        rows.append(
            Check(
                "screw holds",
                subject,
                " + ".join(crossed) or "no bone",
                "",
                " + ".join(screw.holds),
                PASS if crossed == screw.holds else FAIL,
                f"it must hold {' and '.join(screw.holds)}",
            )
        )
        inside = sum(b - a for _, a, b in shaft)
        rows.append(
            Check(
                "screw purchase",
                subject,
                float(inside),
                "mm",
                f">= {s.min_purchase:g}",
                WARN if inside < s.min_purchase else PASS,
                "length of the shaft in bone",
            )
        )
        share = inside / (screw.length - screw.head_height)
        rows.append(
            Check(
                "screw shaft in bone",
                subject,
                100.0 * share,
                "%",
                f">= {100 * s.min_shaft_share:g}",
                WARN if share < s.min_shaft_share - 1e-9 else PASS,
                "share of the shaft below the plate that lies in bone (the rest is in a gap)",
            )
        )
        got = purchase(path, screw.holds, max_gap=np.inf)
        to_cortex = got.far_cortex - screw.length if got.valid else float("nan")
        status = (
            FAIL
            if not got.valid or to_cortex < 0.0
            else WARN
            if to_cortex < s.tip_margin
            else PASS
        )
        rows.append(
            Check(
                "screw tip to far cortex",
                subject,
                float(to_cortex),
                "mm",
                f">= {s.tip_margin:g}",
                status,
                "the tip breaches the far cortex"
                if status == FAIL
                else "the tip is at the cortex",
            )
        )
        touched = _forbidden_contacts(construct, screw, collider, solid)
        rows.append(
            Check(
                "screw contacts",
                subject,
                ", ".join(touched) or "none",
                "",
                "none",
                FAIL if touched else PASS,
                "enters a bone it must not touch or a joint that keeps moving",
            )
        )
    return rows


def _bounds(meshes: Iterable[trimesh.Trimesh]) -> np.ndarray:
    bounds = np.array([m.bounds for m in meshes])
    return np.array([bounds[:, 0].min(axis=0), bounds[:, 1].max(axis=0)])


def _forbidden_contacts(construct, screw, collider, solid) -> list[str]:
    touched = []
    # A screw may graze the bones fused with those it holds (the fusion site), no other.
    block = {b for held in screw.holds for b in construct.fused_with(held)}
    for bone, mesh in _near(construct.bones, solid.bounds, 0.0).items():
        if bone not in block and intersects(collider, Collider.of(mesh)):
            touched.append(bone)
    for layer in construct.moving_cartilage():
        if _near({"": layer.mesh}, solid.bounds, 0.0) and intersects(
            collider, Collider.of(layer.mesh)
        ):
            touched.append(f"{layer.joint} cartilage")
    held = screw.holds
    for a, b in itertools.pairwise(held):
        if b not in construct.fused_with(a):
            touched.append(f"unfused {a}-{b} joint")
    return touched


def clearance_checks(construct: Construct, s: CheckSettings) -> list[Check]:
    """Return the smallest distance between any two screws of all implants."""
    screws = [
        (f"{i.family} / {sc.name}", sc.solid()) for i in construct.implants for sc in i.screws
    ]
    if len(screws) < 2:
        return []
    colliders = [Collider.of(solid) for _, solid in screws]
    best = (np.inf, "")
    for i in range(len(screws)):
        for j in range(i + 1, len(screws)):
            if intersects(colliders[i], colliders[j]):
                distance = 0.0
            else:
                distance = proximity(colliders[i], colliders[j]).distance
            if distance < best[0]:
                best = (distance, f"{screws[i][0]} and {screws[j][0]}")
    distance, pair = best
    status = FAIL if distance <= 0.0 else WARN if distance < s.screw_clearance else PASS
    return [
        Check(
            "screw-screw clearance",
            pair,
            float(distance),
            "mm",
            f">= {s.screw_clearance:g}",
            status,
            "the closest two screws" + (" collide" if status == FAIL else ""),
        )
    ]


# -- extension sweep and cartilage --------------------------------------------------------
def impingement_checks(construct: Construct, s: CheckSettings) -> list[Check]:
    """Return the first extension angle at which the implants, and at which the fused
    bones, touch the fixed bone of the joint the region extends at (the wrist's radius)."""
    if not construct.implants:
        return []
    sweep = sweep_extension(construct, s.impingement_max_deg, s.impingement_step_deg)
    limit = f"none up to {s.impingement_max_deg:g}"
    if sweep is None:
        region = construct.anatomy.region
        pivot = None if region is None else region.extension_pivot
        return [
            Check(
                "impingement in extension",
                "implants" + (f" / {pivot[0]}" if pivot else ""),
                None,
                "deg",
                limit,
                INFO,
                f"not checked: the anatomy has no {pivot[0]}-{pivot[1]} joint"
                if pivot
                else "not checked: the anatomy's region names no joint to extend about",
            )
        ]
    rows = []
    for what, angle, part, status in (
        ("implants", sweep.implant_contact_deg, sweep.implant_part, WARN),
        ("fused bones", sweep.bone_contact_deg, sweep.bone_part, INFO),
    ):
        rows.append(
            Check(
                "impingement in extension",
                f"{what} / {sweep.obstacle}" + (f" ({part})" if part else ""),
                angle if angle is not None else "none",
                "deg" if angle is not None else "",
                limit,
                status if angle is not None else PASS,
                f"the {part} touches the {sweep.obstacle} at {angle:.1f} deg of extension"
                if angle is not None
                else "",
            )
        )
    return rows


def cartilage_checks(construct: Construct, s: CheckSettings) -> list[Check]:
    """Return warnings for cartilage left between fused bones and for layers that reach
    into what faces them (the facing layer or bone) over more than `s.cartilage_overlap`
    of their area, measured on the layers as they are; and, for information, where the
    layers were fitted to a narrow joint space."""
    rows = []
    for layer in construct.cartilage:
        if layer.facing in construct.fused_with(layer.bone) and layer.facing != layer.bone:
            rows.append(
                Check(
                    "cartilage in a fusion",
                    f"{layer.joint} ({layer.bone})",
                    round(layer.volume, 1),
                    "mm^3",
                    "0",
                    WARN,
                    "the bones are fused but this cartilage was not removed",
                )
            )
    layers = construct.cartilage
    overlaps = overlap_fractions(layers, construct.bones)
    overlapping = [(o, layer) for o, layer in zip(overlaps, layers, strict=True) if o > 0.0]
    worst, joints = max(overlaps, default=0.0), sorted({layer.joint for _, layer in overlapping})
    subject = "all joints"
    if overlapping:
        _, layer = max(overlapping, key=lambda pair: pair[0])
        subject = f"{len(joints)} joints, worst {layer.joint} ({layer.bone})"
    rows.append(
        Check(
            "cartilage overlap",
            subject,
            100.0 * worst,
            "%",
            f"<= {100 * s.cartilage_overlap:g}",
            WARN if worst > s.cartilage_overlap else PASS,
            "the layers on both sides are together thicker than the joint space at "
            f"{', '.join(joints)}; gap-limited cartilage fits them to it",
        )
    )
    fitted = [layer for layer in layers if layer.thinned_fraction > 0.0 or layer.trimmed_area]
    if fitted:
        most = max(fitted, key=lambda layer: layer.thinned_fraction)
        bare = sorted({layer.joint for layer in fitted if layer.trimmed_area > 0.0})
        trimmed = sum(layer.trimmed_area for layer in fitted)
        rows.append(
            Check(
                "cartilage fitted to the joint space",
                f"{len({layer.joint for layer in fitted})} joints, most {most.joint} "
                f"({most.bone})",
                100.0 * most.thinned_fraction,
                "%",
                "-",
                INFO,
                "thinner than the study's thickness over that share of the layer, where the "
                "joint space is narrower than two layers (down to "
                f"{min(float(layer.thickness.min()) for layer in fitted):.2f} mm), at "
                f"{', '.join(sorted({layer.joint for layer in fitted}))}"
                + (
                    f"; {trimmed:.1f} mm^2 left bare where the bones all but touch, at "
                    f"{', '.join(bare)}"
                    if bare
                    else ""
                ),
            )
        )
    return rows


def ligament_checks(construct: Construct) -> list[Check]:
    """Return, for each ligament whose straight spring between its insertion centres runs
    through bone, a row for information (the FE model's springs are straight: it needs to
    know, and follows the line of action's via points instead); a warning where the line
    of action itself, insertion to via points to insertion, cuts a bone of the finished
    construct (a bone moved or the wrapping failed: the springs would run through it)."""
    rows = []
    for lig in construct.ligaments:
        straight, path = lig.crossings(construct.bones)
        if not straight and not path:
            continue
        through = ", ".join(f"{bone} {mm:.1f} mm" for bone, mm in straight.items())
        wraps = sorted({v.bone for v in lig.via})
        note = (
            f"a straight spring would run through {through}"
            if straight
            else "a straight spring clears the bones"
        )
        cuts = ", ".join(f"{bone} {mm:.1f} mm" for bone, mm in path.items())
        note += (
            f"; its line of action also cuts {cuts}"
            if path
            else f"; its line of action wraps over the {', '.join(wraps)}, and the FE "
            "model's springs follow it (vsurgery.model.ligaments)"
            if wraps
            else ""
        )
        rows.append(
            Check(
                "ligament line of action",
                f"{lig.abbreviation} ({lig.bones[0]}-{lig.bones[1]})",
                float(sum(path.values()) if path else sum(straight.values())),
                "mm",
                "0 in bone",
                WARN if path else INFO,
                note,
            )
        )
    return rows
