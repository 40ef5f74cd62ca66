"""An implant's plate and screws in the FE model: bonded screws, plate-bone contact.

As the reference study models them:
- screws bonded to bone: each screw's surface within `BOND_MM` of a bone it holds (its
  shaft in the drill hole, which has the screw's own shape) is tied to that bone's surface
  (``screw-lunate-1-lunate-tie``);
- the plate bonded to the screw heads: the screw's surface within `BOND_MM` of the plate
  (its head in its hole) is tied to the plate (``screw-lunate-1-plate-tie``). A screw node
  tied to the plate is not tied to a bone too (each slave node has one master);
- plate-bone contact by penalty, 600 N/mm, friction 0.37: the plate's surface near each
  bone it may rest on, against that bone (``dorsal-spider-lunate-contact``). The study's
  "normal stiffness 600 N/mm" is taken as the penalty per unit area (600 MPa/mm), the form
  a surface-to-surface penalty takes in both solvers. The plate lies in a bed reamed to
  its shape, but a bone meshed coarser than the plate overlaps it by up to a millimetre
  where its facets cut the bed's curves: the plate faces with a node inside the bone's
  mesh (``dorsal-spider-lunate-seat``) start touching it, unloaded (a clearance of 0), the
  others keep their gaps, so that the overlap is no load in either solver (CalculiX has
  no per-point strain-free overclosure; both read a clearance alike).

Screws are the slave side of their ties (their mesh is the finer one); ties rather than
shared nodes, because the screws are meshed on their own (a fine, regular mesh of a
cylinder) and a bone meshed with its holes need not match it node for node.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vsurgery.errors import ModelError
from vsurgery.geometry.collision import signed_distance
from vsurgery.model.builder import ModelBuilder

#: A screw face is bonded to a body when its centre lies this close to it, mm (the drill
#: hole is the screw's shape; the bone's mesh follows it within the meshing envelope).
BOND_MM = 0.25
#: Plate faces within this distance of a bone may come into contact with it, mm.
CONTACT_REACH_MM = 1.0


@dataclass(frozen=True)
class ImplantSettings:
    """The plate-bone interaction: penalty `stiffness` MPa/mm, Coulomb `friction`."""

    stiffness: float = 600.0
    friction: float = 0.37
    adjust: float = 0.0


def screw_body(implant, screw) -> str:
    """The FE body name of `screw` of `implant` (``dorsal-spider-lunate-1``)."""
    return f"{implant.family}-{screw.name}"


def model_implant(
    builder: ModelBuilder, implant, settings: ImplantSettings, bond: float = BOND_MM
) -> dict[str, Any]:
    """Add the ties and contacts of `implant` (its plate and screws already added as bodies
    named `implant.family` and `screw_body`); return what model.json says of them.

    bond : mm, how close a screw face must lie to a body to be bonded to it (at least
        `BOND_MM`; more where the bodies' meshes follow their surfaces more loosely)
    """
    plate = implant.family
    plate_surface = builder.surface_mesh(plate)
    record: dict[str, Any] = {"plate": plate, "screws": [], "contacts": []}
    for screw in implant.screws:
        name = screw_body(implant, screw)
        body = builder.body(name)
        in_plate = builder.faces_near(name, plate_surface, bond)
        tied_nodes = np.unique(body.faces[in_plate]) if len(in_plate) else np.zeros(0, int)
        entry: dict[str, Any] = {
            "screw": name,
            "holds": list(screw.holds),
            "diameter_mm": float(screw.diameter),
            "length_mm": float(screw.length),
            "head_height_mm": float(screw.head_height),
            "ties": [],
        }
        if len(in_plate):
            slave = builder.face_surface(f"{name}-head", name, in_plate)
            master = builder.face_surface(
                f"{plate}-{screw.name}-hole", plate, _near_faces(builder, plate, name, 2 * bond)
            )
            builder.tie(f"{name}-plate-tie", slave, master, 2 * bond)
            entry["ties"].append(f"{name}-plate-tie")
        for bone in screw.holds:
            faces = builder.faces_near(name, builder.surface_mesh(bone), bond)
            faces = faces[~np.isin(body.faces[faces], tied_nodes).any(axis=1)]
            if not len(faces):
                raise ModelError(
                    f"screw {name} holds the {bone}, but no face of its shaft lies within "
                    f"{bond:g} mm of the {bone}'s mesh: its hole is not in the bone (not "
                    "drilled, or closed by the mesh); it would float in the bone"
                )
            slave = builder.face_surface(f"{name}-in-{bone}", name, faces)
            master = builder.face_surface(
                f"{bone}-{screw.name}-hole", bone, _near_faces(builder, bone, name, 2 * bond)
            )
            builder.tie(f"{name}-{bone}-tie", slave, master, 2 * bond)
            entry["ties"].append(f"{name}-{bone}-tie")
            tied_nodes = np.union1d(tied_nodes, np.unique(body.faces[faces]))
        record["screws"].append(entry)
    for bone in implant.seat_bones:
        bone_surface = builder.surface_mesh(bone)
        faces = builder.faces_near(plate, bone_surface, CONTACT_REACH_MM)
        if not len(faces):
            continue
        master = builder.face_surface(
            f"{bone}-under-{plate}", bone, _near_faces(builder, bone, plate, CONTACT_REACH_MM)
        )
        # each face node (corners and mid-sides) measured once, though faces share them
        face_nodes = builder.body(plate).faces[faces]
        nodes, where = np.unique(face_nodes, return_inverse=True)
        inside = signed_distance(bone_surface, builder.nodes[nodes], CONTACT_REACH_MM) > 0.0
        seated = inside[where.reshape(face_nodes.shape)].any(axis=1)  # NaN (far): outside
        for which, surface, pair, clearance in (
            (~seated, f"{plate}-on-{bone}", f"{plate}-{bone}-contact", None),
            (seated, f"{plate}-seated-on-{bone}", f"{plate}-{bone}-seat", 0.0),
        ):
            if not which.any():
                continue
            slave = builder.face_surface(surface, plate, faces[which])
            builder.contact(
                pair,
                slave,
                master,
                settings.stiffness,
                settings.friction,
                settings.adjust,
                clearance=clearance,
            )
            record["contacts"].append(pair)
    return record


def _near_faces(
    builder: ModelBuilder, body: str, other: str, reach: float = 2 * BOND_MM
) -> np.ndarray:
    """Return `body`'s boundary faces within `reach` mm of `other`'s surface."""
    return builder.faces_near(body, builder.surface_mesh(other), reach)
