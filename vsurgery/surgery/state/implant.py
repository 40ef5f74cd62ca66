"""An implant as placed on a construct: the plate solid, its screws, and the bone work.

An implant family (a plugin of the implants hook, `vsurgery.plugins.types.ImplantFamily`)
proposes a `Placement` from the construct's landmarks and builds an `Implant` from it. Any
part of the placement can be overridden by the user (`Placement.overridden`): where the
plate sits, how it is turned, and each screw's angulation within its hole's cone and
length.

Conventions (mm, degrees):
- a plate frame is (3, 3) with columns (e1, e2, e3): e3 is the plate normal pointing away
  from the bone, e1 the plate's reference axis (its long axis, or the direction its first
  hole is numbered from);
- a screw's `head` is the centre of the top of its head, flush with the plate's outer
  surface; `axis` points from the head into the bone; `length` runs from the head's top to
  the tip (the head is part of the length);
- screws are modelled without threads, as the reference study does: the shaft is a
  cylinder of the thread's major diameter, and the drill hole is the screw's own shape, so
  screw and bone share their interface (bonded in the FE model).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
import trimesh

from vsurgery.errors import InputError, SurgeryError
from vsurgery.geometry.transforms import (
    angle_between,
    apply,
    frame_from_normal,
    rotation_matrix,
    tilt_and_azimuth,
    tilted,
    unit,
)

#: The closing radius that turns a bone height map into the surface a plate must sit flush
#: with, mm: it fills joint lines and the four-corner pit (up to 6 mm across).
FLUSH_CLOSING_MM = 3.0

#: Facets of a screw's circular sections: 20 sides with the radius scaled so that the
#: polygon's area is the circle's (drilled volumes and shaft stiffness stay exact).
SCREW_SECTIONS = 20
_AREA_SCALE = float(np.sqrt(2.0 * np.pi / (SCREW_SECTIONS * np.sin(2.0 * np.pi / SCREW_SECTIONS))))


@dataclass(frozen=True)
class ScrewChoice:
    """The surgeon's choice for one screw: its angulation from the hole's nominal axis
    (`tilt_deg` within the hole's cone, toward `azimuth_deg` measured about the hole axis
    from the plate's e1 axis; None: aimed by the implant for the most purchase) and its
    `length` in mm (None: the longest stock length that ends a set margin short of the far
    cortex), or whether the hole is left `empty` (True: by the surgeon's choice; None: left
    empty only where no direction in its cone holds and each bone it was to hold keeps
    another screw that does, `vsurgery.surgery.screws.screw_set.fit_screws`; False: always
    filled)."""

    tilt_deg: float | None = None
    azimuth_deg: float = 0.0
    length: float | None = None
    empty: bool | None = None

    @property
    def aimed(self) -> bool:
        """Whether the direction is fixed (a tilt is given)."""
        return self.tilt_deg is not None

    def to_dict(self) -> dict[str, Any]:
        """Return the choice as plain data (for construct.json and plan files)."""
        out: dict[str, Any] = {}
        if self.tilt_deg is not None:
            out |= {"tilt_deg": self.tilt_deg, "azimuth_deg": self.azimuth_deg}
        if self.length is not None:
            out["length"] = self.length
        if self.empty is not None:
            out["empty"] = self.empty
        return out


@dataclass(frozen=True)
class Placement:
    """Where an implant sits: the plate `origin` (3,) mm, its `frame` (3, 3) (columns e1, e2,
    e3 = plate normal away from the bone), and a `ScrewChoice` per screw name."""

    origin: np.ndarray
    frame: np.ndarray
    screws: Mapping[str, ScrewChoice] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=np.float64))
        object.__setattr__(self, "frame", np.asarray(self.frame, dtype=np.float64))
        object.__setattr__(self, "screws", MappingProxyType(dict(self.screws)))

    @property
    def normal(self) -> np.ndarray:
        """The plate normal e3, pointing away from the bone, (3,)."""
        return self.frame[:, 2]

    @property
    def empty_holes(self) -> tuple[str, ...]:
        """The holes left empty (`ScrewChoice.empty`), in the placement's order."""
        return tuple(name for name, choice in self.screws.items() if choice.empty)

    def choice(self, screw: str) -> ScrewChoice:
        """Return the choice for `screw` (straight along the hole axis, automatic length)."""
        return self.screws.get(screw, ScrewChoice())

    def overridden(self, overrides: Mapping[str, Any], screw_names: tuple[str, ...]) -> Placement:
        """Return this placement with the user's `overrides` applied.

        Keys (all optional): ``origin`` (3,) mm, replaces the plate origin; ``shift`` (3,)
        mm, moves it; ``normal`` (3,), the new plate normal (e1 kept as close as possible);
        ``long_axis`` (3,), the new e1 direction (projected onto the plate plane);
        ``spin_deg``, a turn of the plate about its normal; ``screws``, a table by screw
        name of ``tilt_deg``, ``azimuth_deg``, ``length`` (mm) and ``empty`` (true or false:
        see `ScrewChoice`). Screw names must be in `screw_names`.
        """
        known = {"origin", "shift", "normal", "long_axis", "spin_deg", "screws"}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise InputError(f"placement: unknown key(s) {unknown}; known: {sorted(known)}")
        origin = _vector(overrides, "origin", self.origin)
        origin = origin + _vector(overrides, "shift", np.zeros(3))
        frame = self.frame
        if "normal" in overrides:
            frame = frame_from_normal(_vector(overrides, "normal", None), frame[:, 0])
        if "long_axis" in overrides:
            frame = frame_from_normal(frame[:, 2], _vector(overrides, "long_axis", None))
        if "spin_deg" in overrides:
            frame = rotation_matrix(frame[:, 2], float(overrides["spin_deg"])) @ frame
        screws = dict(self.screws)
        for name, choice in dict(overrides.get("screws", {})).items():
            if name not in screw_names:
                raise InputError(
                    f"placement: no screw {name!r} on this implant; screws: {list(screw_names)}"
                )
            extra = sorted(set(choice) - {"tilt_deg", "azimuth_deg", "length", "empty"})
            if extra:
                raise InputError(
                    f"placement: screw {name!r}: unknown key(s) {extra}; "
                    "known: azimuth_deg, empty, length, tilt_deg"
                )
            if not isinstance(choice.get("empty", False), bool):
                raise InputError(
                    f"placement: screw {name!r}: empty must be true or false, "
                    f"got {choice['empty']!r}"
                )
            screws[name] = replace(self.choice(name), **choice)
        return Placement(origin=origin, frame=frame, screws=screws)

    def to_dict(self) -> dict[str, Any]:
        """Return the placement as plain data (for construct.json)."""
        return {
            "origin": self.origin.tolist(),
            "frame_columns_e1_e2_e3": self.frame.T.tolist(),
            "screws": {name: c.to_dict() for name, c in self.screws.items()},
        }


def _vector(table: Mapping[str, Any], key: str, default: np.ndarray | None) -> np.ndarray:
    if key not in table:
        assert default is not None
        return default
    value = np.asarray(table[key], dtype=np.float64)
    if value.shape != (3,) or not np.all(np.isfinite(value)):
        raise InputError(f"placement: {key} must be three finite numbers, got {table[key]!r}")
    return value


@dataclass(frozen=True)
class Screw:
    """A locking screw as placed: geometry in mm, `holds` the bones it must hold in the
    order it crosses them, `hole_axis` and `cone_deg` the hole's nominal axis and the
    angulation it allows, `seat` (3,) mm the centre of the hole's seat on the plate's outer
    surface, where the head's top belongs (None: the screw's own `head`), `reference` a
    direction of the plate (its e1) that fixes the solid's facets about the axis."""

    name: str
    head: np.ndarray
    axis: np.ndarray
    length: float
    diameter: float
    head_diameter: float
    head_height: float
    holds: tuple[str, ...]
    hole_axis: np.ndarray
    cone_deg: float
    seat: np.ndarray | None = None
    reference: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "head", np.asarray(self.head, dtype=np.float64))
        seat = self.head if self.seat is None else self.seat
        object.__setattr__(self, "seat", np.asarray(seat, dtype=np.float64))
        object.__setattr__(self, "axis", unit(self.axis))
        object.__setattr__(self, "hole_axis", unit(self.hole_axis))
        if self.reference is not None:
            object.__setattr__(self, "reference", np.asarray(self.reference, dtype=np.float64))
        if not self.length > self.head_height:
            raise SurgeryError(
                f"screw {self.name}: length {self.length:.1f} mm is not longer than its "
                f"head ({self.head_height:.1f} mm)"
            )

    @property
    def tip(self) -> np.ndarray:
        """The screw's tip, (3,) mm."""
        return self.head + self.length * self.axis

    @property
    def seat_offset(self) -> float:
        """How far the head's top lies from its hole's seat, mm: 0 when the screw is seated
        (a variable-angle head turns about the seat's centre)."""
        return float(np.linalg.norm(self.head - self.seat))

    @property
    def angulation_deg(self) -> float:
        """The angle between the screw and its hole's nominal axis, degrees."""
        return float(angle_between(self.axis, self.hole_axis))

    def solid(self) -> trimesh.Trimesh:
        """Return the screw as one closed solid: a conical locking head over a cylindrical
        shaft with a 0.3 mm chamfer at the tip (built once; the mesh is shared)."""
        return self._solid

    @cached_property
    def _solid(self) -> trimesh.Trimesh:
        r_head = self.head_diameter / 2.0
        r_under = head_radius_under(self.head_diameter, self.head_height, self.diameter)
        r = self.diameter / 2.0
        chamfer = min(0.3, 0.5 * (self.length - self.head_height))
        profile = np.array(
            [
                [0.0, 0.0],
                [r_head, 0.0],
                [r_under, self.head_height],
                [r, self.head_height],
                [r, self.length - chamfer],
                [r - chamfer, self.length],
                [0.0, self.length],
            ]
        )
        profile[:, 0] *= _AREA_SCALE
        mesh = trimesh.creation.revolve(profile, sections=SCREW_SECTIONS)
        # revolve() builds about +z from the origin: turn +z onto the axis, move to the head.
        # The facets' phase follows the plate's `reference` axis (not the world's), so the
        # solid moves with the construct.
        reference = self.reference if self.reference is not None else _any_perpendicular(self.axis)
        if np.linalg.norm(np.cross(reference, self.axis)) < 1e-6:
            reference = _any_perpendicular(self.axis)
        frame = frame_from_normal(self.axis, reference)
        transform = np.eye(4)
        transform[:3, :3] = frame
        transform[:3, 3] = self.head
        return mesh.apply_transform(transform)

    def to_dict(self) -> dict[str, Any]:
        """Return the screw as plain data (for construct.json)."""
        return {
            "name": self.name,
            "head_mm": self.head.tolist(),
            "axis": self.axis.tolist(),
            "tip_mm": self.tip.tolist(),
            "length_mm": self.length,
            "diameter_mm": self.diameter,
            "head_diameter_mm": self.head_diameter,
            "head_height_mm": self.head_height,
            "holds": list(self.holds),
            "angulation_deg": self.angulation_deg,
            "cone_deg": self.cone_deg,
        }


def head_radius_under(head_diameter: float, head_height: float, diameter: float) -> float:
    """Return the radius (mm) of a locking head where it meets the shaft: it tapers from
    `head_diameter` over `head_height` along a 10 deg half-angle thread cone, down to no
    less than the shaft's `diameter`."""
    return max(0.5 * head_diameter - head_height * np.tan(np.radians(10.0)), 0.5 * diameter)


def _any_perpendicular(axis: np.ndarray) -> np.ndarray:
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    return np.cross(axis, helper)


def screw_axis(hole_axis: np.ndarray, choice: ScrewChoice, frame: np.ndarray) -> np.ndarray:
    """Return the axis of a screw in a hole: the hole's nominal `hole_axis` tilted by the
    `choice` (straight if it gives no tilt), azimuth from the plate's e1 axis."""
    reference = frame[:, 0] if abs(np.dot(frame[:, 0], hole_axis)) < 0.99 else frame[:, 1]
    return tilted(hole_axis, choice.tilt_deg or 0.0, choice.azimuth_deg, reference)


def screw_choice(
    hole_axis: np.ndarray, axis: np.ndarray, frame: np.ndarray, length: float | None = None
) -> ScrewChoice:
    """Return the `ScrewChoice` that gives `axis` in a hole with `hole_axis`: the inverse of
    `screw_axis`."""
    reference = frame[:, 0] if abs(np.dot(frame[:, 0], hole_axis)) < 0.99 else frame[:, 1]
    tilt, azimuth = tilt_and_azimuth(hole_axis, axis, reference)
    return ScrewChoice(tilt_deg=round(tilt, 3), azimuth_deg=round(azimuth, 3), length=length)


@dataclass(frozen=True)
class Reamer:
    """Bone work that seats a plate: `tool` (a closed solid, mm) is cut from each of
    `bones` (and only those: a reamer that reaches another bone shows as interference)."""

    tool: trimesh.Trimesh
    bones: tuple[str, ...]


@dataclass(frozen=True)
class Implant:
    """A plate and its screws as placed on a construct, with the bone work it needs.

    `seat_bones` are the bones the plate rests on. `flush_tolerance` (mm) is set for a
    plate that must sit flush: no part of it may stand above the original bone surface by
    more than this. `parameters` are the family's, as resolved for this placement
    (`place_implant` records them). Materials are named as the reference study gives
    them (plate titanium grade 4, screws Ti-6Al-4V); the FE model maps the names to
    constants.
    """

    family: str
    placement: Placement
    plate: trimesh.Trimesh
    screws: tuple[Screw, ...]
    reamers: tuple[Reamer, ...]
    seat_bones: tuple[str, ...]
    flush_tolerance: float | None = None
    plate_material: str = "titanium-grade-4"
    screw_material: str = "ti-6al-4v"
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))
        if not self.plate.is_watertight:
            raise SurgeryError(f"implant {self.family}: the plate is not a closed solid")

    def moved(self, transform: np.ndarray) -> Implant:
        """Return the implant moved by the rigid `transform` (4, 4)."""
        rotation = transform[:3, :3]
        placement = Placement(
            origin=apply(transform, self.placement.origin[None])[0],
            frame=rotation @ self.placement.frame,
            screws=self.placement.screws,
        )
        screws = tuple(
            replace(
                s,
                head=apply(transform, s.head[None])[0],
                seat=apply(transform, s.seat[None])[0],
                axis=rotation @ s.axis,
                hole_axis=rotation @ s.hole_axis,
                reference=None if s.reference is None else rotation @ s.reference,
            )
            for s in self.screws
        )
        reamers = tuple(
            Reamer(r.tool.copy().apply_transform(transform), r.bones) for r in self.reamers
        )
        return replace(
            self,
            placement=placement,
            plate=self.plate.copy().apply_transform(transform),
            screws=screws,
            reamers=reamers,
        )

    def to_dict(self) -> dict[str, Any]:
        """Return the implant as plain data (for construct.json): family, parameters,
        placement, plate volume, screws, reamed bones and materials."""
        return {
            "family": self.family,
            "parameters": dict(self.parameters),
            "placement": self.placement.to_dict(),
            "plate_volume_mm3": float(self.plate.volume),
            "plate_material": self.plate_material,
            "screw_material": self.screw_material,
            "seat_bones": list(self.seat_bones),
            "flush_tolerance_mm": self.flush_tolerance,
            "screws": [s.to_dict() for s in self.screws],
            "reamed_bones": sorted({b for r in self.reamers for b in r.bones}),
        }
