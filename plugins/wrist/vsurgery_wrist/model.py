"""The wrist in its FE model: how its joints are modelled, and the study's two load cases.

As the reference study models them (Faudot et al., arXiv 2201.11475):

- frictional contact at the radiocarpal and intercarpal joints that still move (the core's
  default for joints with cartilage on both sides);
- tied contact at the carpometacarpal joints and between trapezium and trapezoid; the
  pisiform tied to the triquetrum too: it is loaded by neither task and, held by one
  ligament, would float;
- the TFCC as compression springs from the ulnar head to the lunate and the triquetrum
  with the stiffness of cartilage (``TFCC-lunate``, ``TFCC-triquetrum``): the ulnocarpal
  cartilage is not meshed;
- the scaphotrapezial and scaphotrapezoidal joints as such springs too
  (``scaphoid-trapezium-springs``, ``scaphoid-trapezoid-springs``; the study does not say
  how it models them): they carry the thumb's load to the scaphoid, and the shipped wrist's
  bones lie within the joint finder's 3 mm of each other there over only about 25 mm^2, so
  a meshed layer bears some 2.6 MPa at the full grip on cartilage whose modulus is 1.66 MPa
  and turns inside out (docs/evaluation.md). The joint model's ``scaphotrapezial``
  parameter ``contact`` models them as the other moving joints instead (for bones whose
  joint surfaces are larger, or meshes fine enough to carry the layers);
- the carpometacarpal ligaments (``CMC-mc3``: a dorsal and a palmar link between each
  metacarpal's base and the carpal it is tied to) and the radial collateral ligament
  (``RCL``, radial styloid to scaphoid) as rigid connectors;
- after a scaphoidectomy, compression-only springs in the emptied space from the
  scaphoid fossa of the radius to the trapezium and the trapezoid
  (``scaphoid-springs-trapezium``, ``scaphoid-springs-trapezoid``), of the total stiffness
  of the cartilage they replace: the radioscaphoid joint in series with the scaphotrapezial
  and scaphotrapezoidal joints in parallel, each joint's two layers in series
  (k = M A / (t + t'), the excised side's layer as thick as the one left facing it).

Springs that stand for cartilage are as stiff as a layer of it held between two bones:
M A / t, M its constrained modulus (`vsurgery.model.materials.layer_modulus`: 14.1 MPa for
the study's Table 1 constants, where E A / t with E = 1.66 MPa would make them 8.5 times
softer than the meshed layers beside them).

Load cases (N, deg):
- ``max-grip``: the five metacarpal forces along each one's long axis toward the carpus,
  each metacarpal's distal end free to move only along that axis, the proximal radius and
  ulna fixed;
- ``push-up``: the carpus and metacarpals turned into extension about the radiolunate
  joint, 100 N on the palmar surface of the lunate and of the triquetrum toward dorsal (the
  carpus's dorsal direction, after the extension), the proximal radius and ulna fixed; the
  metacarpals free (the study's), or with ``metacarpals = "guided"`` each one's distal end
  moving only along its long axis, as in the grip (the hand resting on the chair). Free,
  the hand is held by nothing but the radiocarpal contact, the ligaments and the TFCC, and
  a static solve does not settle (docs/evaluation.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from vsurgery.errors import ModelError
from vsurgery.geometry.transforms import rotation_about
from vsurgery.model.joints import (
    cartilage_springs,
    compression_springs,
    joint_faces,
    nearest_nodes,
)
from vsurgery.model.materials import layer_modulus
from vsurgery_wrist.names import FOREARM, METACARPALS

#: Joints the model ties besides the carpometacarpal ones.
TIED = ("trapezium-trapezoid", "triquetrum-pisiform")
#: Joints the model carries on cartilage springs (see the module).
SPRUNG = ("scaphoid-trapezium", "scaphoid-trapezoid")
#: Each end of the radius and ulna held within this length of its proximal end, mm.
FIXED_END_MM = 3.0
#: The metacarpals' loaded and guided distal ends, mm.
LOADED_END_MM = 3.0
#: Rigid links per carpometacarpal ligament and for the radial collateral ligament.
CMC_LINKS = 2
RCL_LINKS = 3


# -- joints ----------------------------------------------------------------------------
def treat(joint, construct, scaphotrapezial: str = "springs", **parameters: Any) -> str | None:
    """Return how the wrist's `joint` is modelled (None: the core's default);
    `scaphotrapezial` ``springs`` or ``contact``: the `SPRUNG` joints' treatment."""
    if joint.kind == "carpometacarpal" or joint.name in TIED:
        return "tie"
    if joint.kind == "ulnocarpal":
        return "none"  # the TFCC springs stand for it (`extras`)
    if joint.name in SPRUNG:
        return scaphotrapezial
    return None


def extras(builder, **parameters: Any) -> dict[str, Any]:
    """Add the TFCC springs, the rigid ligaments and, after a scaphoidectomy, the springs
    in its place; return what model.json says of them."""
    construct = builder.construct
    joints = {j.name: j for j in construct.anatomy.joints}
    out: dict[str, Any] = {"TFCC": [], "rigid_ligaments": [], "scaphoid_springs": None}
    for bone in ("lunate", "triquetrum"):
        joint = joints.get(f"ulna-{bone}")
        if joint is not None and {"ulna", bone} <= set(builder.bones):
            out["TFCC"].append(cartilage_springs(builder, f"TFCC-{bone}", joint, source="ulna"))
    for joint in construct.anatomy.joints:
        if joint.kind == "carpometacarpal" and set(joint.bones) <= set(builder.bones):
            out["rigid_ligaments"].append(_cmc_ligament(builder, joint))
    rsc = joints.get("radius-scaphoid")
    if rsc is not None and {"radius", "scaphoid"} <= set(builder.bones):
        out["rigid_ligaments"].append(_radial_collateral(builder))
    if "scaphoid" not in builder.bones and "radius" in builder.bones:
        out["scaphoid_springs"] = _scaphoid_springs(builder, joints)
    return out


def _cmc_ligament(builder, joint) -> str:
    """Link the dorsal- and palmar-most nodes of the metacarpal's joint surface to the
    carpal's nearest nodes."""
    mc, carpal = (
        (joint.bones[1], joint.bones[0]) if joint.bones[1].startswith("mc") else joint.bones
    )
    faces = joint_faces(builder, joint, mc)
    body = builder.body(mc)
    nodes = np.unique(body.faces[faces][:, :3]) if len(faces) else np.unique(body.faces[:, :3])
    dorsal = builder.nodes[nodes] @ builder.direction(mc, "dorsal")
    ends = nodes[[int(np.argmax(dorsal)), int(np.argmin(dorsal))]][:CMC_LINKS]
    partners = nearest_nodes(builder, carpal, builder.nodes[ends])
    name = f"CMC-{mc}-{carpal}"
    builder.rigid_connectors(name, np.column_stack([ends, partners]), ligament="carpometacarpal")
    return name


def _radial_collateral(builder) -> str:
    """Link the radial styloid's nodes to the scaphoid's nearest nodes."""
    styloid = builder.landmark("radius", "radial_styloid")
    body = builder.body("radius")
    corners = np.unique(body.faces[:, :3])
    order = np.argsort(np.linalg.norm(builder.nodes[corners] - styloid, axis=1))
    ends = corners[order[:RCL_LINKS]]
    partners = nearest_nodes(builder, "scaphoid", builder.nodes[ends])
    builder.rigid_connectors(
        "RCL", np.column_stack([ends, partners]), ligament="radial collateral"
    )
    return "RCL"


def _scaphoid_springs(builder, joints: Mapping[str, Any]) -> dict[str, Any]:
    """Add the compression springs from the scaphoid fossa to the trapezium and trapezoid
    (see the module); return their stiffness and where it came from."""
    construct = builder.construct
    fossa = joints.get("radius-scaphoid")
    if fossa is None:
        raise ModelError("the scaphoid springs need the radius-scaphoid joint of the anatomy")
    modulus = layer_modulus(builder.materials["cartilage"])

    def stiffness(joint, bone: str) -> tuple[float, dict[str, float]]:
        layer = next(
            (x for x in construct.cartilage if x.joint == joint.name and x.bone == bone), None
        )
        if layer is not None:
            area, t = layer.area, layer.mean_thickness
            return modulus * area / (2.0 * t), {"area_mm2": area, "layers_mm": 2.0 * t}
        surface = joint.surface(bone)
        gap = float(np.mean(surface.gap))
        return modulus * surface.area / gap, {"area_mm2": surface.area, "gap_mm": gap}

    k_proximal, proximal = stiffness(fossa, "radius")
    distal = {}
    for bone in ("trapezium", "trapezoid"):
        joint = joints.get(f"scaphoid-{bone}")
        if joint is not None and bone in builder.bones:
            distal[bone] = (joint, *stiffness(joint, bone))
    if not distal:
        return {"note": "no trapezium or trapezoid facet to spring to"}
    k_distal = sum(k for _, k, _ in distal.values())
    total = 1.0 / (1.0 / k_proximal + 1.0 / k_distal)
    source = builder.joint_patch(fossa, "radius")
    record: dict[str, Any] = {
        "total_stiffness_N_per_mm": total,
        "radioscaphoid": {"stiffness_N_per_mm": k_proximal, **proximal},
        "sets": {},
    }
    for bone, (joint, k, figures) in distal.items():
        target = builder.joint_patch(joint, bone)
        name = f"scaphoid-springs-{bone}"
        compression_springs(
            builder,
            name,
            source,
            "radius",
            target,
            bone,
            total * k / k_distal,
            replaces=f"cartilage of radius-scaphoid and {joint.name}",
        )
        record["sets"][name] = {
            "stiffness_N_per_mm": total * k / k_distal,
            f"{joint.name}": figures,
        }
    return record


# -- load cases ------------------------------------------------------------------------
def _fix_forearm(builder) -> None:
    for bone in FOREARM:
        if bone not in builder.bones:
            raise ModelError(f"the wrist's load cases hold the forearm, but there is no {bone}")
        builder.fix(builder.end_nodes(bone, "proximal", FIXED_END_MM))


def _guide_metacarpals(builder, case: str) -> dict[str, tuple[str, np.ndarray]]:
    """Let each metacarpal's distal end move only along its long axis; return by
    metacarpal its end's node set and the axis (unit, distal)."""
    guided = {}
    for mc in METACARPALS:
        if mc not in builder.bones:
            raise ModelError(f"{case} guides {mc}, which the construct does not have")
        end = builder.end_nodes(mc, "distal", LOADED_END_MM)
        axis = builder.axis(mc)
        builder.slide(end, axis)
        guided[mc] = (end, axis)
    return guided


def apply_max_grip(builder, **forces: float) -> None:
    """Maximum-strength grip (see the module): `forces` are ``mc1_force`` .. ``mc5_force``, N."""
    _fix_forearm(builder)
    for mc, (end, axis) in _guide_metacarpals(builder, "max-grip").items():
        builder.force(f"{mc}-grip", end, -forces[f"{mc}_force"] * axis)


def extension_pose(construct, extension: float, **parameters: Any) -> dict[str, np.ndarray]:
    """Return the push-up pose: every bone but the radius and ulna turned `extension` deg
    into extension about the radiolunate joint (`vsurgery.surgery.checks.impingement`)."""
    from vsurgery.surgery.checks.impingement import extension_axis

    found = extension_axis(construct)
    if found is None:
        raise ModelError(
            "push-up turns the carpus about the radiolunate joint: no radius or lunate"
        )
    pivot, axis = found
    turn = rotation_about(axis, extension, pivot)
    return {bone: turn for bone in construct.bones if bone not in FOREARM}


def apply_push_up(
    builder,
    extension: float,
    lunate_force: float,
    triquetrum_force: float,
    metacarpals: str = "free",
) -> None:
    """Push-up from a chair (see the module); `metacarpals` ``guided``: each metacarpal's
    distal end moves only along its long axis, as in the grip."""
    _fix_forearm(builder)
    if metacarpals == "guided":
        _guide_metacarpals(builder, "push-up")
    dorsal = builder.direction("lunate", "dorsal")
    for bone, force in (("lunate", lunate_force), ("triquetrum", triquetrum_force)):
        if bone not in builder.bones:
            raise ModelError(f"push-up loads the {bone}, which the construct does not have")
        palm = builder.patch(bone, -dorsal, cone_deg=60.0, name="palmar")
        builder.force(f"{bone}-push-up", palm, force * dorsal)
    del extension
