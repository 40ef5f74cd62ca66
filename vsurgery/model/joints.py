"""How the joints of a construct become interactions of its FE model.

Each joint of the anatomy whose two bones are both still there is modelled one way
(`Treatment`):

- ``contact``: frictional penalty contact between the tops of the two cartilage layers
  (a joint that still moves; the default where both sides have cartilage);
- ``tie``: the two cartilage tops bonded (a joint the model holds still: the
  carpometacarpal joints of a wrist), or the bone surfaces if there is no cartilage;
- ``fused``: the two bone surfaces bonded across the joint space (bones fused by surgery:
  the default for a joint inside a `FusedBlock`; their cartilage was removed);
- ``springs``: compression springs from one bone's joint surface to the other with the
  stiffness of the cartilage they stand for (M A / gap, M the cartilage's constrained
  modulus: `vsurgery.model.materials.layer_modulus`; a fibrocartilage disc such as the
  wrist's TFCC), no cartilage meshed;
- ``none``: nothing (the bones do not touch in the model).

A joint model plugin (`vsurgery.plugins.types.JointModel`) chooses the treatment of its
region's joints and adds what its anatomy needs besides (ligaments as rigid connectors,
springs where a bone was excised); where it says nothing, the defaults above apply.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from vsurgery.errors import ModelError
from vsurgery.model.builder import ModelBuilder
from vsurgery.model.materials import layer_modulus
from vsurgery.model.parts import ON_PATCH_MM
from vsurgery.surgery.state.ligaments import GRAZE_MM, segment_crossings

CONTACT = "contact"
TIE = "tie"
FUSED = "fused"
SPRINGS = "springs"
NONE = "none"
TREATMENTS = (CONTACT, TIE, FUSED, SPRINGS, NONE)


@dataclass(frozen=True)
class JointContactSettings:
    """Contact and tie settings of the joints.

    friction : Coulomb coefficient between cartilage layers (the study: 0.02)
    stiffness : MPa/mm, the contact penalty between cartilage layers: pressure per mm of
        overclosure, stiff against the layers' own compliance (E / t is about 2 MPa/mm for
        0.8 mm of cartilage) yet far below bone's
    adjust : mm, initial gaps up to this are closed before the solve by moving the slave
        nodes onto the master; 0 by default: where the two layers overlap (a fixed
        thickness in a narrow joint) the move would crush the slave's wedges (ccx then
        stops on a nonpositive Jacobian); layers that meet need none
    clearance : mm, the initial gap of every point of a cartilage top facing the other
        (`ContactPair.clearance`): 0 by default, the two layers of a joint touching from
        the start wherever they face each other, strain-free. The layers are meshed apart
        (by `CLEARANCE_MM` at least, more where the joint space is wider than two of the
        study's layers or the coarse mesh leaves it: medians of 0.1 to 1.4 mm on the
        shipped wrist at h = 5 mm); in the living joint the cartilage fills that space. A
        carpus that must first cross those gaps is held by nothing but its ligaments and
        the solver's stabilisation meanwhile (with dampers of 1e-7 it flew off in the first
        correction); closed, its joints hold it from the first increment (with dampers of
        1e-8, to 30% of the grip load). None: the geometric gaps
    tie_margin : mm, a tie bonds slave nodes up to its joint's gap (the 90th percentile
        of its joint surfaces' gaps) plus this
    """

    friction: float = 0.02
    stiffness: float = 50.0
    adjust: float = 0.0
    clearance: float | None = 0.0
    tie_margin: float = 0.3


def default_treatment(joint, construct) -> str:
    """Return how `joint` is modelled when no joint model says otherwise."""
    a, b = joint.bones
    if construct.block_of(a) is not None and construct.block_of(a) is construct.block_of(b):
        return FUSED
    sides = {layer.bone for layer in construct.cartilage if layer.joint == joint.name}
    return CONTACT if sides == {a, b} else NONE


def joint_faces(builder: ModelBuilder, joint, bone: str) -> np.ndarray:
    """Return the boundary faces (indices) of `bone`'s body on its patch of `joint`."""
    return builder.faces_near(bone, builder.joint_patch(joint, bone), ON_PATCH_MM)


def model_joint(
    builder: ModelBuilder,
    joint,
    treatment: str,
    settings: JointContactSettings,
) -> dict | None:
    """Add the interactions of `joint` as `treatment` says; return what model.json says
    of it (None for ``none``)."""
    a, b = joint.bones
    name = joint.name
    # Most of the joint space, not its widest reach at the rim of the patches.
    gaps = np.concatenate([s.gap for s in joint.surfaces])
    tolerance = max(float(np.percentile(gaps, 90)), 0.0) + settings.tie_margin
    if treatment == NONE:
        return None
    if treatment in (CONTACT, TIE, FUSED):
        # Each side: its cartilage's top where it has a meshed layer, else its bone's own
        # surface on the joint (fused bones have none; a layer too small for the mesh).
        sides = {}
        for bone in (a, b):
            top = f"{bone}-cartilage-{joint.other(bone)}"
            if treatment != FUSED and top in builder.bodies:
                sides[bone] = (f"{top}-top", len(builder.body(top).faces))
            else:
                faces = joint_faces(builder, joint, bone)
                if not len(faces):
                    return {
                        "joint": name,
                        "treatment": treatment,
                        "note": "no faces: not modelled",
                    }
                surface = builder.face_surface(f"{bone}-{name}-joint", bone, faces)
                sides[bone] = (surface, len(faces))
        # The side with fewer faces is the slave: its nodes are checked against the other.
        slave, master = (sides[k][0] for k in sorted(sides, key=lambda k: sides[k][1]))
        if treatment == CONTACT:
            builder.contact(
                f"{name}-contact",
                slave,
                master,
                settings.stiffness,
                settings.friction,
                settings.adjust,
                settings.clearance,
            )
            return {"joint": name, "treatment": CONTACT, "pair": f"{name}-contact"}
        builder.tie(f"{name}-{treatment}", slave, master, tolerance)
        return {"joint": name, "treatment": treatment, "tie": f"{name}-{treatment}"}
    if treatment == SPRINGS:
        springs = cartilage_springs(builder, f"{name}-springs", joint)
        return {"joint": name, "treatment": SPRINGS, "springs": springs}
    raise ModelError(f"joint {name}: unknown treatment {treatment!r}; known: {TREATMENTS}")


def cartilage_springs(
    builder: ModelBuilder,
    name: str,
    joint,
    source: str | None = None,
) -> str:
    """Add compression-only springs across `joint` from the corner nodes of `source`'s
    joint patch (default: the joint's first bone) to the nearest nodes of the other bone's
    surface: each of stiffness M A / gap (A the node's share of the patch area, gap its
    distance across), standing for the model's cartilage filling the joint space (M its
    `layer_modulus`, MPa); a node whose spring would cross a third bone gets none. Return
    the spring set's name."""
    modulus = layer_modulus(builder.materials["cartilage"])
    source = source or joint.bones[0]
    target = joint.other(source)
    faces = joint_faces(builder, joint, source)
    if not len(faces):
        raise ModelError(f"{name}: no surface of {source} on the joint {joint.name}")
    body = builder.body(source)
    corners = body.faces[faces][:, :3]
    points = builder.nodes[corners]
    area = 0.5 * np.linalg.norm(
        np.cross(points[:, 1] - points[:, 0], points[:, 2] - points[:, 0]), axis=1
    )
    nodes, inverse = np.unique(corners.ravel(), return_inverse=True)
    node_area = np.bincount(inverse, weights=np.repeat(area / 3.0, 3))
    other = builder.body(target)
    target_nodes = np.unique(other.faces[:, :3])
    distance, nearest = cKDTree(builder.nodes[target_nodes]).query(builder.nodes[nodes])
    pairs = np.column_stack([nodes, target_nodes[nearest]])
    # A spring that would cut through a third bone stands for no cartilage: left out.
    clear = clear_of_bones(builder, pairs, (source, target))
    pairs, distance, node_area = pairs[clear], distance[clear], node_area[clear]
    if not len(pairs):
        raise ModelError(f"{name}: every spring from {source} to {target} crosses another bone")
    gap = np.maximum(distance, 1e-3)
    stiffness = modulus * node_area / gap
    _spring_group(builder, name, pairs, stiffness, joint.name, area.sum(), modulus)
    return name


def _spring_group(builder, name, pairs, stiffness, joint, area, modulus) -> None:
    """Add compression-only springs of individual stiffness as one set per stiffness
    decile (a spring set has one curve): their total stiffness is kept exactly."""
    order = np.argsort(stiffness)
    groups = np.array_split(order, min(10, len(order)))
    for k, group in enumerate(groups):
        k_mean = float(stiffness[group].mean())
        builder.spring_set(
            f"{name}-{k + 1}" if len(groups) > 1 else name,
            pairs[group],
            [-1.0, 0.0, 1.0],
            [-k_mean, 0.0, 0.0],
            kind="compression-only (cartilage)",
            joint=joint,
            group=name,
            stiffness_N_per_mm=k_mean * len(group),
            springs=len(group),
            modulus_MPa=modulus,
            area_mm2=float(area) if k == 0 else 0.0,
        )


def compression_springs(
    builder: ModelBuilder,
    name: str,
    source: trimesh.Trimesh,
    source_bone: str,
    target: trimesh.Trimesh,
    target_bone: str,
    total_stiffness: float,
    count: int = 12,
    **details,
) -> str:
    """Add up to `count` compression-only springs of `total_stiffness` N/mm in all from
    `source_bone` to `target_bone` across the space between them (the scaphoid fossa to the
    trapezium after a scaphoidectomy): from surface nodes of `target_bone` next to points
    spread over its patch `target`, each to the node of `source_bone` next to the point of
    the patch `source` nearest it; a spring that would cut through another bone is left out.
    Return the name."""
    a = spread(np.asarray(target.vertices), count)
    _, nearest = cKDTree(np.asarray(source.vertices)).query(a)
    b = np.asarray(source.vertices)[nearest]
    pairs = np.unique(
        np.column_stack(
            [nearest_nodes(builder, source_bone, b), nearest_nodes(builder, target_bone, a)]
        ),
        axis=0,
    )
    pairs = pairs[clear_of_bones(builder, pairs, (source_bone, target_bone))]
    if not len(pairs):
        raise ModelError(
            f"{name}: every spring from {source_bone} to {target_bone} would cut through "
            "another bone"
        )
    k = total_stiffness / len(pairs)
    builder.spring_set(
        name,
        pairs,
        [-1.0, 0.0, 1.0],
        [-k, 0.0, 0.0],
        kind="compression-only",
        group=name,
        stiffness_N_per_mm=total_stiffness,
        springs=len(pairs),
        **details,
    )
    return name


def clear_of_bones(builder: ModelBuilder, pairs: np.ndarray, ends: tuple[str, str]) -> np.ndarray:
    """Return which springs (node `pairs` (s, 2)) between the bones `ends` stay out of
    every other bone (cross none by more than `GRAZE_MM`), (s,) bool."""
    meshes = {bone: builder.surface_mesh(bone) for bone in builder.bones if bone not in ends}
    return np.array(
        [
            not any(
                mm > GRAZE_MM for mm in segment_crossings(builder.nodes[pair], meshes)[0].values()
            )
            for pair in pairs
        ],
        dtype=bool,
    )


def spread(vertices: np.ndarray, count: int) -> np.ndarray:
    """Return `count` of the points `vertices` (n, 3) spread far apart (farthest-point
    sampling from the one nearest their centre; all of them if there are fewer)."""
    chosen = [int(np.argmin(np.linalg.norm(vertices - vertices.mean(axis=0), axis=1)))]
    distance = np.linalg.norm(vertices - vertices[chosen[0]], axis=1)
    for _ in range(min(count, len(vertices)) - 1):
        chosen.append(int(np.argmax(distance)))
        distance = np.minimum(distance, np.linalg.norm(vertices - vertices[chosen[-1]], axis=1))
    return vertices[chosen]


def nearest_nodes(builder: ModelBuilder, bone: str, points: np.ndarray) -> np.ndarray:
    """Return, for each of `points` (k, 3) mm, the boundary corner node of `bone` nearest
    it (model node indices)."""
    corners = np.unique(builder.body(bone).faces[:, :3])
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    _, index = cKDTree(builder.nodes[corners]).query(points)
    return corners[index]


def treatments(construct, joint_model, parameters: Mapping | None = None) -> dict[str, str]:
    """Return each joint's treatment (joints whose bones are both in the construct): the
    joint model's where it gives one, else `default_treatment`."""
    result = {}
    for joint in construct.anatomy.joints:
        if not all(b in construct.bones for b in joint.bones):
            continue
        chosen = None
        if joint_model is not None:
            chosen = joint_model.treat(joint, construct, **dict(parameters or {}))
        chosen = chosen or default_treatment(joint, construct)
        if chosen not in TREATMENTS:
            raise ModelError(
                f"joint {joint.name}: treatment {chosen!r} from the joint model; known: "
                f"{', '.join(TREATMENTS)}"
            )
        result[joint.name] = chosen
    return result
