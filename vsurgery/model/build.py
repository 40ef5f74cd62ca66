"""Build the FE model of a construct under a load case.

    built = build_model(construct, registry, load_case="max-grip")
    write_deck(built.model), built.summary  # model.inp, model.json

The stages, each named in `BuiltModel.seconds`:

1. *treat*: how each joint is modelled (`vsurgery.model.joints`), from the joint model of
   the construct's region (a `JointModel` plugin) and the defaults;
2. *mesh*: every bone (cortical shell, cancellous core), plate and screw in quadratic
   tetrahedra with no edge longer than the mesh size (`vsurgery.model.parts`, cached), and
   every cartilage layer of a joint modelled by contact or a tie as quadratic wedges on its
   bone's own surface (`vsurgery.model.cartilage`);
3. *pose*: the bones moved into the load case's pose (a rigid motion per bone: the wrist
   extended for a push-up), everything attached moving with them, so that what follows
   sees the bones as they will be loaded;
4. *interactions*: joints, implants (`vsurgery.model.implants`), and what the joint
   model adds;
5. *ligaments*: springs over the bones (`vsurgery.model.ligaments`);
6. *load*: the load case's boundary conditions and loads, named by bones, landmarks, axes
   and patches (`ModelBuilder`), each force times `ModelSettings.load_scale`;
7. *check*: element quality of every part (`vsurgery.model.quality`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from vsurgery.errors import InputError, ModelError
from vsurgery.fe.materials import material_models
from vsurgery.fe.model import FEModel, Step
from vsurgery.model.builder import ModelBuilder
from vsurgery.model.cartilage import assign_faces, mesh_layer, separate
from vsurgery.model.implants import BOND_MM, ImplantSettings, model_implant, screw_body
from vsurgery.model.joints import CONTACT, TIE, JointContactSettings, model_joint, treatments
from vsurgery.model.ligaments import SPRINGS_PER_LIGAMENT, add_ligament
from vsurgery.model.materials import MaterialLibrary
from vsurgery.model.parts import MeshJob, Refinement, mesh_parts, segment_distances

#: The mesh sizes a model may be built at, mm: below, a wrist has millions of elements;
#: above, a 2.6 mm cortex has no element through it.
MESH_SIZE_RANGE = (0.5, 5.0)
#: Bone within this distance of a screw's axis, mm, is meshed at
#: `ModelSettings.bone_near_screws_mesh_size`: the screw's radius (1.2 mm) and a layer of
#: elements around its hole.
NEAR_SCREW_MM = 3.0
#: Bone within this distance of a refined joint's articular patch, mm, is meshed at
#: `ModelSettings.bone_at_joints_mesh_size`. A face that carries the patch's cartilage has
#: its centre on the patch (`vsurgery.model.parts.ON_PATCH_MM`), and `refine` bisects an
#: edge by where its midpoint lies: a third of a 5 mm face's median from its centre, plus
#: the spacing of the patch's vertices (under a millimetre). At 1.5 mm the trapezium's
#: layer facing the trapezoid kept a 4.9 mm edge.
NEAR_JOINT_MM = 2.5
#: Rounds of thinning two layers of a joint apart where their tops still meet.
SEPARATION_ROUNDS = 3
#: The step's stabilisation (`vsurgery.fe.model.Step`): bones that only cartilage contact
#: and ligaments hold are held by viscous dampers of this share of their mean diagonal
#: stiffness while the load ramps up, then settled at the full load. About the stiffness
#: of the cartilage that carries them: at 1e-4 (400 times that) the coarse dorsal
#: construct's ramp converged, but its dampers still carried 95% of the load at its end,
#: and settling crept (89% two increments later); at 2.5e-7 they carried 49% at the
#: ramp's end and 18% four settling increments later.
STABILISATION = 2.5e-7
#: The step's force tolerance (`vsurgery.fe.model.Step`), a share of the largest nodal
#: force: cartilage contact on faceted layers stalled at 1e-4 of it (a contact point's
#: force turning on and off), some 1e-6 of the applied load; CalculiX's default is 5e-3 of
#: the mean nodal force.
FORCE_TOLERANCE = 1e-3
#: The largest `ModelSettings.load_scale`: ten times a load case is far beyond what the
#: tissues' constants were measured for.
LOAD_SCALE_MAX = 10.0


@dataclass(frozen=True)
class ModelSettings:
    """How a construct becomes an FE model (mm, MPa).

    mesh_size : the longest element edge of the bones, mm (the study: 1.8)
    implant_mesh_size : the longest element edge of plates and screws, mm (a 2.4 mm screw
        and a 1.5 mm plate need a finer mesh than the bones to bend)
    envelope : how far the meshed surfaces may lie from the construct's, mm
    bone_near_screws_mesh_size : the longest element edge of bone within `NEAR_SCREW_MM`
        of a screw's axis, mm (None: `mesh_size`, no refinement): at 5 mm, the bone's
        elements are twice a 2.4 mm screw's diameter, and two meshings of one construct
        gave implant peaks of 63 and 151 MPa in the same screw. Opt-in (the study's
        ``[mesh]`` key, ``vsurgery model --bone-near-screws-mesh-size``): of two refined
        meshings of the radial construct one did not solve (docs/evaluation.md)
    bone_at_joints_mesh_size : the longest element edge of bone within `NEAR_JOINT_MM` of
        the articular patches of the `refined_joints`, mm (None: `mesh_size`), and so of
        the cartilage wedges on them: the shipped wrist's scaphotrapezial patches are about
        20 mm^2 (ten wedges at 5 mm), and under the grip those wedges turned inside out
    refined_joints : the joints `bone_at_joints_mesh_size` applies to, by name (None: every
        joint modelled by contact)
    cortex : the cortical shell's thickness, mm (the study: 2.6)
    cartilage_rows : rows of quadratic wedges through a cartilage layer's thickness (one:
        two rows of the coarse wrist's 0.35 to 0.8 mm layers on 5 mm faces are wedges 15
        to 30 times wider than thick, and the narrow joints' crushed under the grip; the
        coarse dorsal construct's capitate-trapezoid wedges turned inside out while it
        settled with 18% of the load still on the dampers, where one row settled it)
    springs_per_ligament : parallel springs each ligament is spread over
    materials : the material of each tissue (`MaterialLibrary`)
    joints : contact and tie settings of the joints (`JointContactSettings`)
    implants : the plate-bone contact (`ImplantSettings`)
    joint_model : the name of the `JointModel` plugin to use; "auto" takes the one whose
        region is the anatomy's (none found: the defaults alone), "none" none
    joint_parameters : the joint model's parameters by name (the wrist's
        ``scaphotrapezial``: ``springs`` or ``contact``); the rest take their defaults
    workers : processes meshing bodies side by side (None: one per core, at most 2)
    load_scale : every force of the load case times this (1: the load case as given; a
        tenth is a model CalculiX solves where the whole grip it does not; a thousandth
        shows what a solver carries at rest, docs/calculix-crosscheck.md)
    """

    mesh_size: float = 1.8
    implant_mesh_size: float = 0.8
    envelope: float = 0.1
    bone_near_screws_mesh_size: float | None = None
    bone_at_joints_mesh_size: float | None = None
    refined_joints: tuple[str, ...] | None = None
    cortex: float = 2.6
    cartilage_rows: int = 1
    springs_per_ligament: int = SPRINGS_PER_LIGAMENT
    materials: MaterialLibrary = field(default_factory=MaterialLibrary.study)
    joints: JointContactSettings = field(default_factory=JointContactSettings)
    implants: ImplantSettings = field(default_factory=ImplantSettings)
    joint_model: str = "auto"
    joint_parameters: Mapping[str, Any] = field(default_factory=dict)
    workers: int | None = None
    load_scale: float = 1.0

    def __post_init__(self) -> None:
        lo, hi = MESH_SIZE_RANGE
        for name in ("bone_near_screws_mesh_size", "bone_at_joints_mesh_size"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, self.mesh_size)
        if self.refined_joints is not None:
            object.__setattr__(self, "refined_joints", tuple(self.refined_joints))
        for name in (
            "mesh_size",
            "implant_mesh_size",
            "bone_near_screws_mesh_size",
            "bone_at_joints_mesh_size",
        ):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not lo <= value <= hi
            ):
                raise InputError(
                    f"{name.replace('_', ' ')} {value!r} mm is outside [{lo}, {hi}] mm"
                )
        if not 0.01 <= self.envelope <= 0.5 * self.mesh_size:
            raise InputError(
                f"envelope {self.envelope} mm: expected 0.01 mm to half the mesh size"
            )
        if not 0.5 <= self.cortex <= 5.0:
            raise InputError(f"cortex {self.cortex} mm: expected 0.5 to 5 mm")
        if not 1 <= self.cartilage_rows <= 6:
            raise InputError(f"cartilage rows {self.cartilage_rows}: expected 1 to 6")
        if not 1 <= self.springs_per_ligament <= 20:
            raise InputError(f"springs per ligament {self.springs_per_ligament}: expected 1 to 20")
        if not 0 < self.load_scale <= LOAD_SCALE_MAX:
            raise InputError(
                f"load scale {self.load_scale!r}: expected more than 0 and at most "
                f"{LOAD_SCALE_MAX:g}"
            )

    def to_dict(self) -> dict[str, Any]:
        """Return the settings as plain data (for model.json)."""
        return {
            "mesh_size_mm": self.mesh_size,
            "implant_mesh_size_mm": self.implant_mesh_size,
            "envelope_mm": self.envelope,
            "bone_near_screws_mesh_size_mm": self.bone_near_screws_mesh_size,
            "bone_at_joints_mesh_size_mm": self.bone_at_joints_mesh_size,
            "refined_joints": None if self.refined_joints is None else list(self.refined_joints),
            "cortex_mm": self.cortex,
            "cartilage_rows": self.cartilage_rows,
            "springs_per_ligament": self.springs_per_ligament,
            "joints": self.joints.__dict__,
            "implants": self.implants.__dict__,
            "joint_model": self.joint_model,
            "joint_parameters": dict(self.joint_parameters),
            "load_scale": self.load_scale,
        }


@dataclass(frozen=True, eq=False)
class BuiltModel:
    """An FE model with what it is made of: the builder (bodies, named things), the
    settings, the load case and its parameters, the constitutive model of each material
    (`vsurgery.fe.materials.material_models`), and the seconds of each stage."""

    model: FEModel
    builder: ModelBuilder
    settings: ModelSettings
    load_case: str
    parameters: Mapping[str, Any]
    treatments: Mapping[str, str]
    joint_model: str | None
    records: Mapping[str, Any]
    materials: Mapping[str, Any]
    seconds: Mapping[str, float]
    load_shares: Mapping[str, Any] = field(default_factory=dict)
    literature: Mapping[str, Any] = field(default_factory=dict)


def find_joint_model(registry: Any, construct, name: str):
    """Return the `JointModel` plugin called `name`; for "auto", the one whose region is
    the construct's anatomy's (its ``region`` metadata), or None; "none": None."""
    if name == "none":
        return None
    if name != "auto":
        return registry.joint_model(name)
    from vsurgery.plugins.types import JointModel

    return registry.for_region(JointModel, construct.anatomy.metadata.get("region"))


def build_model(
    construct,
    registry: Any,
    load_case: str,
    parameters: Mapping[str, Any] | None = None,
    settings: ModelSettings | None = None,
    heading: str = "",
) -> BuiltModel:
    """Return the FE model of `construct` under the registered load case `load_case` with
    its `parameters` (see the module)."""
    settings = settings or ModelSettings()
    seconds: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        seconds[stage] = seconds.get(stage, 0.0) + now - clock
        clock = now

    case = registry.load_case(load_case)
    values = case.resolve(parameters or {})
    joint_model = find_joint_model(registry, construct, settings.joint_model)
    if joint_model is None and settings.joint_parameters:
        raise InputError(
            f"joint parameters {sorted(settings.joint_parameters)} given, but the model has "
            f"no joint model (joint model {settings.joint_model!r})"
        )
    joint_values = {} if joint_model is None else joint_model.resolve(settings.joint_parameters)
    pose = dict(case.pose(construct, **values)) if case.pose is not None else {}
    unknown = sorted(set(pose) - set(construct.bones))
    if unknown:
        raise ModelError(f"load case {load_case!r} poses bones not in the construct: {unknown}")
    treated = treatments(construct, joint_model, joint_values)
    lap("treat")

    builder = ModelBuilder(construct, settings.materials.materials)
    jobs, anchors = [], []
    zones = _refinements(construct, treated, settings)
    for bone, surface in construct.bones.items():
        jobs.append(
            MeshJob(
                bone,
                "bone",
                surface,
                settings.mesh_size,
                settings.envelope,
                construct.original(bone),
                settings.cortex,
                zones.get(bone, ()),
            )
        )
        anchors.append(bone)
    implant_size = settings.implant_mesh_size
    implant_envelope = min(settings.envelope, 0.25 * implant_size)
    for implant in construct.implants:
        anchor = implant.seat_bones[0] if implant.seat_bones else ""
        jobs.append(
            MeshJob(implant.family, "plate", implant.plate, implant_size, implant_envelope)
        )
        anchors.append(anchor)
        for screw in implant.screws:
            name = screw_body(implant, screw)
            jobs.append(MeshJob(name, "screw", screw.solid(), implant_size, implant_envelope))
            anchors.append(anchor)
    for part, anchor in zip(mesh_parts(jobs, settings.workers), anchors, strict=True):
        builder.add_part(part, anchor)
    layers_meshed = _mesh_cartilage(builder, construct, treated, settings, pose)
    lap("mesh")

    for bone, transform in pose.items():
        builder.move(bone, np.asarray(transform, dtype=np.float64))
    lap("pose")

    records: dict[str, Any] = {"joints": [], "ligaments": [], "implants": [], "extras": None}
    joints = {j.name: j for j in construct.anatomy.joints}
    for name, treatment in treated.items():
        record = model_joint(builder, joints[name], treatment, settings.joints)
        if record is not None:
            records["joints"].append(record)
    for implant in construct.implants:
        # A screw is bonded where it lies within the bone's meshing envelope of it.
        bond = max(BOND_MM, settings.envelope + 0.15)
        records["implants"].append(model_implant(builder, implant, settings.implants, bond))
    if joint_model is not None and joint_model.extras is not None:
        records["extras"] = joint_model.extras(builder, **joint_values)
    records["cartilage"] = layers_meshed
    lap("interactions")

    for ligament in construct.ligaments:
        if all(b in builder.bodies for b in ligament.bones):
            records["ligaments"].append(
                add_ligament(builder, ligament, registry, settings.springs_per_ligament)
            )
    lap("ligaments")

    case.apply(builder, **values)
    builder.loads = [
        replace(load, forces=load.forces * settings.load_scale) for load in builder.loads
    ]
    if not builder.boundaries:
        raise ModelError(f"load case {load_case!r} holds nothing: the model would float")
    step = Step(
        name=load_case,
        nlgeom=True,
        time=1.0,
        initial_increment=0.1,
        # a thousandth of the load: below it a wrist's increments only creep (the free
        # hand's push-up crept on at 1e-5 for most of an hour and failed all the same)
        minimum_increment=1e-3,
        maximum_increment=0.25,
        max_increments=400,
        # the carpus slides on its cartilage at mu = 0.02: held by 1e-7 of its stiffness
        # (the embedded solver's default) it flew off in the first correction (a residual
        # of 198 N for 20 N of load)
        stabilisation=STABILISATION,
        force_tolerance=FORCE_TOLERANCE,
    )
    model = builder.model(step, heading or f"vsurgery: {load_case}")
    materials = material_models(model, registry)  # a plugin's constants, checked here
    lap("load")
    return BuiltModel(
        model=model,
        builder=builder,
        settings=settings,
        load_case=load_case,
        parameters=values,
        treatments=treated,
        joint_model=None if joint_model is None else joint_model.name,
        records=records,
        materials=materials,
        seconds=seconds,
        load_shares={} if joint_model is None else dict(joint_model.load_shares),
        literature={} if joint_model is None else dict(joint_model.literature),
    )


def _mesh_cartilage(builder: ModelBuilder, construct, treated, settings, pose) -> list[dict]:
    """Mesh the cartilage layers of the joints modelled by contact or a tie and add them to
    the model, each no thicker than the room its joint leaves in the load case's `pose`
    (the facing bone's mesh seen from the layer's bone as the pose will put them), and the
    two layers of a joint in contact thinned where their faceted tops would still meet
    (`separate`, up to `SEPARATION_ROUNDS` times); return what model.json says of each."""

    def relative(a: str, b: str) -> np.ndarray:
        return np.linalg.inv(pose.get(a, np.eye(4))) @ pose.get(b, np.eye(4))

    wanted = [
        layer
        for layer in construct.cartilage
        if layer.bone in construct.bones
        and layer.facing in construct.bones
        and treated.get(layer.joint) in (CONTACT, TIE)
    ]
    by_bone: dict[str, list] = {}
    for layer in wanted:
        by_bone.setdefault(layer.bone, []).append(layer)
    faces_of = {}
    for bone, layers in by_bone.items():
        for layer, faces in zip(layers, assign_faces(builder.parts[bone], layers), strict=True):
            faces_of[id(layer)] = faces
    limits: dict[int, dict[int, float]] = {id(layer): {} for layer in wanted}

    def mesh(layer):
        facing = builder.surface_mesh(layer.facing)
        turn = relative(layer.bone, layer.facing)
        if not np.allclose(turn, np.eye(4)):
            facing = facing.copy().apply_transform(turn)
        return mesh_layer(
            builder.parts[layer.bone],
            layer,
            faces_of[id(layer)],
            settings.cartilage_rows,
            facing,
            limits[id(layer)],
        )

    meshes = {id(layer): mesh(layer) for layer in wanted}
    pairs = {}
    for layer in wanted:
        if treated[layer.joint] == CONTACT:
            pairs.setdefault(layer.joint, []).append(layer)
    separated = {}
    for joint, (a, b) in ((j, p) for j, p in pairs.items() if len(p) == 2):
        for round_ in range(SEPARATION_ROUNDS):
            ma, mb = meshes[id(a)], meshes[id(b)]
            if ma is None or mb is None:
                break
            caps_a, caps_b = separate(
                (builder.parts[a.bone], ma), (builder.parts[b.bone], mb), relative(a.bone, b.bone)
            )
            if not caps_a and not caps_b:
                break
            for layer, caps in ((a, caps_a), (b, caps_b)):
                for node, cap in caps.items():
                    limits[id(layer)][node] = min(cap, limits[id(layer)].get(node, np.inf))
                meshes[id(layer)] = mesh(layer)
            separated[joint] = round_ + 1
    out = []
    for layer in wanted:
        mesh_ = meshes[id(layer)]
        name = f"{layer.bone}-cartilage-{layer.facing}"
        if mesh_ is None:  # a joint the mesh is too coarse to see: its bone stands in
            out.append(
                {
                    "name": name,
                    "joint": layer.joint,
                    "bone": layer.bone,
                    "wedges": 0,
                    **_fitted(layer),
                    "note": "smaller than an element of the bone's mesh: not meshed",
                }
            )
            continue
        builder.add_cartilage(mesh_)
        out.append(
            {
                "name": mesh_.name,
                "joint": layer.joint,
                "bone": layer.bone,
                "wedges": len(mesh_.elements),
                "area_mm2": round(mesh_.area, 2),
                "construct_area_mm2": round(layer.area, 2),
                "mean_thickness_mm": round(mesh_.mean_thickness, 3),
                **_fitted(layer),
                "faces_left_out_folded": mesh_.dropped_faces,
                "nodes_thinned_to_the_facing_mesh": mesh_.trimmed_nodes,
                "nodes_thinned_apart_from_the_other_layer": len(limits[id(layer)]),
                "separation_rounds": separated.get(layer.joint, 0),
            }
        )
    return out


def _fitted(layer) -> dict:
    """Return where the construct fitted `layer` to its joint space, for model.json: the
    study's thickness for its joint (mm; None for a layer made without it), the share of
    its area made thinner than that (gap-limited, 0 to 1) and the joint surface left bare
    (mm^2), so that a model says where it departs from the study's cartilage."""
    return {
        "study_thickness_mm": layer.nominal,
        "share_fitted_to_the_joint_space": round(layer.thinned_fraction, 4),
        "bare_area_mm2": round(layer.trimmed_area, 2),
    }


def _refinements(construct, treated, settings: ModelSettings) -> dict[str, tuple]:
    """Return by bone the zones of it meshed finer than the bones' size (`Refinement`):
    around the screws (`NEAR_SCREW_MM`) and under the refined joints' articular patches
    (`NEAR_JOINT_MM`); a bone with neither is left out (and keeps its cache key)."""
    joints = {j.name for j in construct.anatomy.joints}
    unknown = sorted(set(settings.refined_joints or ()) - joints)
    if unknown:
        raise InputError(
            f"refined joints {unknown} are not joints of the construct; its joints: "
            f"{sorted(joints)}"
        )
    zones: dict[str, list] = {}
    screw_edge = min(settings.bone_near_screws_mesh_size, settings.mesh_size)
    if screw_edge < settings.mesh_size:
        axes = np.array(
            [(s.head, s.head + s.length * s.axis) for i in construct.implants for s in i.screws]
        ).reshape(-1, 2, 3)
        for bone, surface in construct.bones.items():
            near = _segments_near(axes, surface, NEAR_SCREW_MM)
            if len(near):
                zones.setdefault(bone, []).append(
                    Refinement(screw_edge, NEAR_SCREW_MM, segments=near)
                )
    joint_edge = min(settings.bone_at_joints_mesh_size, settings.mesh_size)
    if joint_edge < settings.mesh_size:
        refined = settings.refined_joints
        patches: dict[str, list] = {}
        for layer in construct.cartilage:
            if layer.bone in construct.bones and (
                layer.joint in refined
                if refined is not None
                else treated.get(layer.joint) == CONTACT
            ):
                patches.setdefault(layer.bone, []).append(np.asarray(layer.base.vertices))
        for bone, points in patches.items():
            zones.setdefault(bone, []).append(
                Refinement(joint_edge, NEAR_JOINT_MM, points=np.vstack(points))
            )
    return {bone: tuple(found) for bone, found in zones.items()}


def _segments_near(segments: np.ndarray, surface, reach: float) -> np.ndarray:
    """Return those of `segments` (k, 2, 3) mm that pass within `reach` mm of a vertex of
    `surface` (mm): the screws whose neighbourhood holds some of the bone. A bone no screw
    comes near keeps the cache key it has without any."""
    distances = segment_distances(np.asarray(surface.vertices), segments)
    return segments[(distances <= reach).any(axis=0)]
