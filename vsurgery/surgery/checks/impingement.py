"""Impingement in extension: turn the fused block about the joint the region extends at
and find the first angle at which the implant (or the bones) touch the bone proximal to it.

The region names that joint (`vsurgery.plugins.types.Region.extension_pivot`: the fixed
bone, the moving one). The wrist's is the radiolunate joint: dorsal plates for four-corner
arthrodesis are known to impinge on the dorsal rim of the radius in extension (Shindle et
al., J Hand Surg Eur 2007: dorsal impingement in 4 of 16 circular plates), and after the
fusion extension happens there. The block turns about the centre of curvature of the
moving bone's articular surface at that joint (a sphere fitted to its joint surface),
about the sagittal plane's normal (the wrist's radio-ulnar axis), distal turning toward
dorsal.

Every angle is one python-fcl collision query per moving part against the fixed bone, on
bounding-volume hierarchies built once; the first contact is refined by bisection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vsurgery.geometry.collision import Collider, intersects
from vsurgery.geometry.fitting import sphere_centre
from vsurgery.geometry.transforms import apply, rotation_about
from vsurgery.surgery.state.construct import Construct
from vsurgery.surgery.steps.alignment import plane_normal

#: Bisection steps that refine a first contact between two sweep angles (step / 2^6).
REFINE = 6


@dataclass(frozen=True)
class Sweep:
    """The result of an extension sweep: the `pivot` (3,) mm and `axis` (3,) it turned
    about, the largest angle tried, and the first angle (deg) at which the implants and at
    which the fused bones touch the `obstacle` (the fixed bone of the joint; None: no
    contact up to `max_deg`), with the part that touched first."""

    obstacle: str
    pivot: np.ndarray
    axis: np.ndarray
    max_deg: float
    implant_contact_deg: float | None
    implant_part: str | None
    bone_contact_deg: float | None
    bone_part: str | None


def extension_joint(construct: Construct) -> tuple[str, str] | None:
    """Return (fixed bone, moving bone) of the joint the construct's region extends at,
    or None when its region names none or the construct lacks either bone."""
    region = construct.anatomy.region
    if region is None or region.extension_pivot is None:
        return None
    fixed, moving = region.extension_pivot
    return (fixed, moving) if fixed in construct.bones and moving in construct.bones else None


def extension_axis(construct: Construct) -> tuple[np.ndarray, np.ndarray] | None:
    """Return (pivot (3,) mm, axis (3,)) of extension at the region's joint
    (`extension_joint`; the wrist's radiolunate joint), or None when there is none."""
    anatomy = construct.anatomy
    bones = extension_joint(construct)
    if bones is None:
        return None
    fixed, moving = bones
    joint = next((j for j in anatomy.joints if set(j.bones) == {fixed, moving}), None)
    if joint is None:
        return None
    mesh = anatomy.bone(moving).mesh
    patch = np.asarray(mesh.triangles_center)[joint.surface(moving).faces]
    centre, _ = sphere_centre(patch)
    pivot = apply(construct.poses[moving], centre[None])[0]
    return pivot, plane_normal(construct, "sagittal")


def sweep_extension(
    construct: Construct, max_deg: float = 40.0, step_deg: float = 1.0
) -> Sweep | None:
    """Return the extension sweep of the fused block that holds the implants (every
    implant and the bones of that block turn together) against the fixed bone of the
    region's joint, from 0 to `max_deg` in steps of `step_deg`; None when there is no such
    joint to turn about."""
    found = extension_axis(construct)
    if found is None:
        return None
    pivot, axis = found
    fixed, moving = extension_joint(construct)  # type: ignore[misc]
    obstacle = Collider.of(construct.bones[fixed], fixed)
    seat = {b for implant in construct.implants for b in implant.seat_bones}
    moving_bones = sorted({b for bone in seat or {moving} for b in construct.fused_with(bone)})
    implant_parts = [
        (f"{implant.family} plate", Collider.of(implant.plate)) for implant in construct.implants
    ] + [
        (f"{implant.family} screw {screw.name}", Collider.of(screw.solid()))
        for implant in construct.implants
        for screw in implant.screws
    ]
    bone_parts = [(b, Collider.of(construct.bones[b])) for b in moving_bones]
    implant_deg, implant_part = first_contact(
        implant_parts, obstacle, pivot, axis, max_deg, step_deg
    )
    bone_deg, bone_part = first_contact(bone_parts, obstacle, pivot, axis, max_deg, step_deg)
    return Sweep(fixed, pivot, axis, max_deg, implant_deg, implant_part, bone_deg, bone_part)


def first_contact(
    parts: list[tuple[str, Collider]],
    obstacle: Collider,
    pivot: np.ndarray,
    axis: np.ndarray,
    max_deg: float,
    step_deg: float,
) -> tuple[float | None, str | None]:
    """Return the first angle (deg) at which any of `parts` (name, collider), turned about
    the line through `pivot` along `axis`, touches `obstacle`, and that part's name; (None,
    None) if none does up to `max_deg`. Steps of `step_deg`, then bisection (`REFINE`)."""

    def touching(angle: float) -> str | None:
        transform = rotation_about(axis, angle, pivot)
        return next((name for name, part in parts if intersects(part, obstacle, transform)), None)

    if not parts:
        return None, None
    hit = touching(0.0)
    if hit:
        return 0.0, hit
    previous = 0.0
    for angle in np.arange(step_deg, max_deg + 1e-9, step_deg):
        hit = touching(float(angle))
        if hit:
            lo, hi = previous, float(angle)
            for _ in range(REFINE):
                mid = 0.5 * (lo + hi)
                found = touching(mid)
                if found:
                    hi, hit = mid, found
                else:
                    lo = mid
            return hi, hit
        previous = float(angle)
    return None, None
