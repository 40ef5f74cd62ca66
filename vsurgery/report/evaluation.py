"""Read a solved FE model joint by joint and part by part: what evaluation.json holds.

Everything is found by the model's names (`vsurgery.model.builder`): bodies, the contact
pairs and spring sets between them, the boundary sets, the implant's blocks and tie
surfaces. The schema (``schema_version`` below, described in docs/evaluation.md):

- ``joint_forces``: for every pair of bones with something between them, the force the
  first exerts on the second (N, global axes), its magnitude and its component along the
  forearm (positive: compression carried distally), and what it is made of (each contact
  pair, spring set and rigid connector that crosses it);
- ``load_share``: the shares (percent, summing to 100) of the groups a joint model declares
  (`vsurgery.plugins.types.JointModel.load_shares`): a group's members are joints (bone
  pairs) or boundary sets (their reactions); a member with nothing in the model (the
  radioscaphoid joint after a scaphoidectomy) is left out; beside each share the literature
  value the joint model gives, and whether the share lies within `SHARE_TOLERANCE_PT`;
- ``implant``: von Mises stress of plate and screws, the peak raw and after the artefact
  filter (`ArtefactFilter`), what the filter dropped, where the peak is, the plate's
  largest high-stress zone (`high_stress_zone`), each screw's axial and bending stress
  where it crosses from one body into the next (`screw_sections`, read as a beam by
  `vsurgery.report.sections`), and the peak in the bone next to the implant
  (`bone_next_to_implant`);
- ``equilibrium_error``: |applied loads + reactions| / |applied loads|;
- ``solver``: which one, its version, increments, Newton iterations, seconds by phase,
  stabilisation share.

Units: N, MPa, mm.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from vsurgery.errors import InputError
from vsurgery.fe.elements import element_type
from vsurgery.fe.meshes import element_volumes
from vsurgery.geometry.rays import bone_paths
from vsurgery.model.implants import screw_body
from vsurgery.report.sections import element_centres, section_stress
from vsurgery.solvers.solution import Solution, von_mises

SCHEMA_VERSION = 1
#: A load share is plausible within this many percentage points of the literature's.
SHARE_TOLERANCE_PT = 10.0
#: Plate elements above this share of the (filtered) peak make its high-stress zones.
ZONE_SHARE = 0.5
#: A screw's section is read over a slab this many implant element sizes thick each side.
SLAB_ELEMENTS = 0.75
#: Bone elements whose centre lies this close to an implant node are next to it, mm.
NEXT_TO_IMPLANT_MM = 1.0
#: The hot spot of a plate or screw is its most stressed this much volume, mm^3
#: (`hot_spot`): a fixed volume, so that its mean stress converges as the implant's mesh
#: is refined where the peak, at a bonded corner, does not.
HOT_SPOT_MM3 = 1.0


@dataclass(frozen=True)
class ArtefactFilter:
    """Which elements the implant's peak stress leaves out, and why.

    rule : ``interface`` (the study's: elements above `threshold_MPa` that touch the bonded
        plate-screw interface, where the bond makes stress that is not physical),
        ``percentile`` (elements above the `percentile` of the implant's element stresses)
        or ``none``
    """

    rule: str = "interface"
    threshold_MPa: float = 500.0
    percentile: float = 99.0

    def __post_init__(self) -> None:
        if self.rule not in ("interface", "percentile", "none"):
            raise InputError(
                f"artefact filter {self.rule!r}: expected 'interface', 'percentile' or 'none'"
            )
        if not self.threshold_MPa > 0 or not 50.0 <= self.percentile < 100.0:
            raise InputError("artefact filter: threshold > 0 MPa, percentile in [50, 100)")

    def describe(self) -> str:
        """One line saying what the filter drops."""
        if self.rule == "interface":
            return (
                f"elements above {self.threshold_MPa:g} MPa touching the bonded plate-screw "
                "interface"
            )
        if self.rule == "percentile":
            return f"elements above the {self.percentile:g}th percentile of the implant's"
        return "nothing"


def _owner_of_nodes(builder) -> np.ndarray:
    """(nodes,) object: the bone each node belongs to ('' for an implant's)."""
    owner = np.full(builder.n_nodes, "", dtype=object)
    for body in builder.bodies.values():
        if body.kind in ("bone", "cartilage"):
            owner[body.nodes] = body.bone
    return owner


def _surface_bone(builder, surface: str, owner: np.ndarray) -> str:
    nodes = builder.surface_nodes(surface)
    bones, counts = np.unique(owner[nodes].astype(str), return_counts=True)
    return str(bones[np.argmax(counts)])


def joint_forces(built, solution: Solution) -> dict[tuple[str, str], dict[str, Any]]:
    """Return, per pair of bones (a, b) in joint order, the force a exerts on b: ``force``
    (3,) N and ``parts`` {contact pair, spring set or connector: (3,) N}."""
    builder, model = built.builder, built.model
    owner = _owner_of_nodes(builder)
    position = builder.nodes + solution.displacement
    out: dict[tuple[str, str], dict[str, Any]] = {}

    def add(a: str, b: str, name: str, force: np.ndarray) -> None:
        if not a or not b or a == b:
            return
        key, sign = ((a, b), 1.0) if (a, b) <= (b, a) else ((b, a), -1.0)
        entry = out.setdefault(key, {"force": np.zeros(3), "parts": {}})
        entry["force"] = entry["force"] + sign * force
        entry["parts"][name] = entry["parts"].get(name, np.zeros(3)) + sign * force

    for pair in model.contacts:
        if pair.name not in solution.contact:
            continue
        slave = _surface_bone(builder, pair.slave, owner)
        master = _surface_bone(builder, pair.master, owner)
        add(master, slave, pair.name, np.asarray(solution.contact[pair.name].force))
    for group, forces in (
        *((s, solution.spring_forces.get(s.name)) for s in model.springs),
        *((c, solution.connector_forces.get(c.name)) for c in model.connectors),
    ):
        if forces is None:
            continue
        i, j = group.nodes[:, 0], group.nodes[:, 1]
        direction = position[i] - position[j]
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
        pull = np.asarray(forces)[:, None] * direction  # on j's bone, toward i (tension)
        for a, b, f in zip(owner[i], owner[j], pull, strict=True):
            add(a, b, group.name, f)
    return out


def load_shares(
    built,
    solution: Solution,
    forces: Mapping[tuple[str, str], Mapping[str, Any]],
    axis: np.ndarray,
) -> dict[str, Any]:
    """Return each declared share group's shares in percent along `axis` (the forearm's,
    distal), with the literature's and the check (see the module)."""
    declared = built.load_shares or {}
    literature = built.literature or {}
    out: dict[str, Any] = {}
    for group, members in declared.items():
        values = {}
        for label, sources in members.items():
            total, found = 0.0, False
            for source in sources:
                if isinstance(source, str):  # a boundary set: its reaction
                    if source in solution.reactions:
                        total += float(np.asarray(solution.reactions[source]) @ axis)
                        found = True
                    continue
                a, b = source
                key, sign = ((a, b), 1.0) if (a, b) <= (b, a) else ((b, a), -1.0)
                if key in forces:
                    total += sign * float(np.asarray(forces[key]["force"]) @ axis)
                    found = True
            if found:
                values[label] = total
        carried = sum(max(v, 0.0) for v in values.values())
        shares = {
            k: 100.0 * max(v, 0.0) / carried if carried > 0 else 0.0 for k, v in values.items()
        }
        reference = next(
            (dict(alt) for alt in literature.get(group, ()) if set(alt) == set(shares)), {}
        )
        checks = {k: abs(shares[k] - ref) <= SHARE_TOLERANCE_PT for k, ref in reference.items()}
        out[group] = {
            "percent": shares,
            "axial_force_N": values,
            "literature_percent": reference,
            "within_10_points": checks,
            "passed": all(checks.values()) if checks else None,
        }
    return out


def _element_von_mises(solution: Solution, block_index: int) -> np.ndarray:
    """(m,) MPa: each element's largest von Mises stress over its integration points."""
    return von_mises(solution.stress[block_index]).max(axis=1)


def implant_stress(built, solution: Solution, artefacts: ArtefactFilter) -> dict[str, Any] | None:
    """Return the implant's stress figures (see the module), or None without an implant."""
    builder, model = built.builder, built.model
    implant_blocks = [i for i, b in enumerate(model.blocks) if b.region in ("plate", "screw")]
    if not implant_blocks:
        return None
    interface = np.zeros(builder.n_nodes, dtype=bool)
    for tie in model.ties:
        if tie.name.endswith("-plate-tie"):
            interface[builder.surface_nodes(tie.slave)] = True
            interface[builder.surface_nodes(tie.master)] = True
    position = builder.nodes + solution.displacement
    block_of = np.concatenate([np.full(len(model.blocks[i]), i) for i in implant_blocks])
    stress = np.concatenate([_element_von_mises(solution, i) for i in implant_blocks])
    conn = [model.blocks[i].connectivity for i in implant_blocks]
    touches = np.concatenate([interface[c].any(axis=1) for c in conn])
    centre = np.concatenate([position[c].mean(axis=1) for c in conn])
    element = np.concatenate([model.blocks[i].ids for i in implant_blocks])
    part = np.array([model.blocks[i].part for i in block_of])
    region = np.array([model.blocks[i].region for i in block_of])
    if artefacts.rule == "interface":
        dropped = touches & (stress > artefacts.threshold_MPa)
    elif artefacts.rule == "percentile":
        dropped = stress > np.percentile(stress, artefacts.percentile)
    else:
        dropped = np.zeros(len(stress), dtype=bool)
    raw, kept = int(np.argmax(stress)), np.flatnonzero(~dropped)
    filtered = int(kept[np.argmax(stress[kept])]) if len(kept) else raw

    def where(k: int) -> dict[str, Any]:
        place = (
            "plate-screw interface"
            if touches[k]
            else ("plate body" if region[k] == "plate" else "screw shaft")
        )
        return {
            "part": str(part[k]),
            "region": str(region[k]),
            "element": int(element[k]),
            "at": place,
            "von_mises_MPa": float(stress[k]),
            "position_mm": centre[k].tolist(),
        }

    parts = sorted(set(part[kept].tolist()))
    plate = [i for i in implant_blocks if model.blocks[i].region == "plate"]
    return {
        "peak_von_mises_MPa": {"raw": float(stress[raw]), "filtered": float(stress[filtered])},
        "peak": {"raw": where(raw), "filtered": where(filtered)},
        "filter": {
            "rule": artefacts.rule,
            "applies_to": artefacts.describe(),
            "elements_dropped": int(dropped.sum()),
            "share_dropped": float(dropped.mean()),
        },
        "elements": len(stress),
        "peak_by_part_MPa": {p: float(stress[kept][part[kept] == p].max()) for p in parts},
        "mean_by_part_MPa": {p: float(stress[kept][part[kept] == p].mean()) for p in parts},
        "plate_zone": high_stress_zone(
            model, solution, plate, ~dropped[np.isin(block_of, plate)], interface
        ),
        "hot_spot": hot_spot(model, solution, implant_blocks),
        "screws": screw_sections(built, solution),
        "bone_next_to_implant": bone_next_to_implant(built, solution),
    }


def high_stress_zone(
    model, solution: Solution, blocks: list[int], kept: np.ndarray, interface: np.ndarray
) -> dict[str, Any] | None:
    """Return the plate's largest high-stress zone: of its elements (`blocks`; `kept` (m,)
    those the artefact filter keeps) above `ZONE_SHARE` of their peak, the largest set that
    shares nodes, by volume: its ``elements``, ``volume_mm3``, ``mean_von_mises_MPa`` (volume
    weighted), ``peak_von_mises_MPa``, ``centre_mm`` and whether it reaches a screw hole
    (``at_screw_hole``: it touches the bonded plate-screw interface). None without a plate."""
    if not blocks:
        return None
    conn = np.concatenate([model.blocks[i].connectivity for i in blocks])
    kinds = [element_type(model.blocks[i].element) for i in blocks]
    stress = np.concatenate([_element_von_mises(solution, i) for i in blocks])
    volume = np.concatenate(
        [
            np.abs(element_volumes(model.nodes, model.blocks[i].connectivity, kind))
            for i, kind in zip(blocks, kinds, strict=True)
        ]
    )
    if not kept.any():
        return None
    high = kept & (stress >= ZONE_SHARE * stress[kept].max())
    chosen = np.flatnonzero(high)
    # elements that share a node are one zone
    corners = conn[chosen][:, : kinds[0].corners]
    rows = np.repeat(np.arange(len(chosen)), corners.shape[1])
    incidence = sp.csr_matrix(
        (np.ones(corners.size), (rows, corners.ravel())), shape=(len(chosen), len(model.nodes))
    )
    _, label = connected_components(incidence @ incidence.T, directed=False)
    sizes = np.bincount(label, weights=volume[chosen])
    zone = chosen[label == int(np.argmax(sizes))]
    centre = (model.nodes + solution.displacement)[conn[zone][:, : kinds[0].corners]]
    return {
        "threshold_MPa": float(ZONE_SHARE * stress[kept].max()),
        "elements": len(zone),
        "volume_mm3": float(volume[zone].sum()),
        "mean_von_mises_MPa": float(np.average(stress[zone], weights=volume[zone])),
        "peak_von_mises_MPa": float(stress[zone].max()),
        "centre_mm": centre.reshape(-1, 3).mean(axis=0).tolist(),
        "at_screw_hole": bool(interface[conn[zone]].any()),
    }


def hot_spot(model, solution: Solution, blocks: list[int]) -> dict[str, Any]:
    """Return the implant's hot spots: for each part (plate, screw) of `blocks`, the
    volume-weighted mean von Mises stress (of each element's mean stress, as
    ``solution.vtu`` shows it) over its most stressed `HOT_SPOT_MM3` of volume, MPa, and
    the largest of them (``implant_MPa``, with its ``part``). Unlike the peak, which sits
    at a corner of a bonded interface and grows as the mesh is refined, the mean over a
    fixed volume converges (docs/evaluation.md); no artefact filter applies to it."""
    stress, volume, part = [], [], []
    for i in blocks:
        block = model.blocks[i]
        kind = element_type(block.element)
        stress.append(von_mises(solution.stress[i].mean(axis=1)))
        volume.append(np.abs(element_volumes(model.nodes, block.connectivity, kind)))
        part.append(np.full(len(block), block.part))
    stress, volume, part = map(np.concatenate, (stress, volume, part))
    by_part = {
        str(name): _hottest_mean(stress[part == name], volume[part == name], HOT_SPOT_MM3)
        for name in sorted(set(part.tolist()))
    }
    worst = max(by_part, key=by_part.get)
    return {
        "volume_mm3": HOT_SPOT_MM3,
        "by_part_MPa": by_part,
        "implant_MPa": by_part[worst],
        "part": worst,
    }


def _hottest_mean(stress: np.ndarray, volume: np.ndarray, amount: float) -> float:
    """Return the volume-weighted mean of `stress` (m,) over the most stressed `amount`
    of `volume` (m,), mm^3 (all of it where there is less), the last element counted in
    part."""
    order = np.argsort(-stress)
    taken = np.minimum(
        volume[order], np.maximum(amount - np.cumsum(volume[order]) + volume[order], 0.0)
    )
    return float(np.sum(stress[order] * taken) / max(float(taken.sum()), 1e-300))


def screw_sections(built, solution: Solution) -> list[dict[str, Any]]:
    """Return, per screw, the beam reading (`vsurgery.report.sections.section_stress`) of
    each section where it crosses from one body into the next along its axis: out of the
    plate into the first bone it holds, from each bone into the next (the middle of the
    space between them); ``sections`` is empty where a section holds too few elements."""
    builder, model = built.builder, built.model
    construct = builder.construct
    placed = {screw_body(i, s): s for i in construct.implants for s in i.screws}
    out = []
    slab = SLAB_ELEMENTS * built.settings.implant_mesh_size
    for implant in built.records.get("implants", ()):
        plate = builder.nodes[builder.body(implant["plate"]).nodes]
        for entry in implant["screws"]:
            name = entry["screw"]
            index = next(i for i, b in enumerate(model.blocks) if b.part == name)
            block = model.blocks[index]
            origin, axis = _screw_axis(builder.nodes[builder.body(name).nodes], plate)
            radius = 0.5 * entry["diameter_mm"]
            # along the screw as placed, through its bones before they were drilled: the
            # meshed bones have its hole, so its axis runs outside them (the radial
            # plate's screws found only the bone beyond their tips)
            screw = placed[name]
            bones = {b: construct.original(b) for b in entry["holds"] if b in construct.bones}
            path = bone_paths(bones, screw.head, screw.axis)[0] if bones else []
            places = []
            if path:
                places.append((f"plate-{path[0].bone}", path[0].enter))
            for before, after in itertools.pairwise(path):
                if before.bone != after.bone:
                    places.append(
                        (f"{before.bone}-{after.bone}", 0.5 * (before.exit + after.enter))
                    )
            sections = []
            for crossing, at in places:
                at = max(at, entry["head_height_mm"] + slab)  # the shaft, not the head
                reading = section_stress(
                    builder.nodes,
                    block.connectivity,
                    element_type(block.element),
                    solution.stress[index],
                    origin,
                    axis,
                    at,
                    radius,
                    slab,
                )
                if reading is not None:
                    sections.append({"crossing": crossing, **reading})
            out.append({"screw": name, "holds": list(entry["holds"]), "sections": sections})
    return out


def _screw_axis(points: np.ndarray, plate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (the head's end on the axis (3,) mm, the unit axis toward the tip) of a
    screw's nodes `points` (its longest principal direction; the head is the end nearer
    the plate's nodes `plate`)."""
    centre = points.mean(axis=0)
    axis = np.linalg.svd(points - centre, full_matrices=False)[2][0]
    along = (points - centre) @ axis
    ends = centre + np.outer([along.min(), along.max()], axis)
    near = cKDTree(plate).query(ends)[0]
    if near[1] < near[0]:
        axis, ends = -axis, ends[::-1]
    return ends[0], axis


def bone_next_to_implant(built, solution: Solution) -> dict[str, Any] | None:
    """Return the von Mises peak of the bone next to the implant: over the bone elements
    whose centre lies within `NEXT_TO_IMPLANT_MM` of a plate or screw node, the peak,
    where (bone, region, element, position) and the peak per bone. None without one."""
    builder, model = built.builder, built.model
    implant = [b for b in builder.bodies.values() if b.kind in ("plate", "screw")]
    bones = [i for i, b in enumerate(model.blocks) if b.region in ("cortical", "cancellous")]
    if not implant or not bones:
        return None
    tree = cKDTree(builder.nodes[np.concatenate([b.nodes for b in implant])])
    best: dict[str, Any] | None = None
    per_bone: dict[str, float] = {}
    position = builder.nodes + solution.displacement
    for i in bones:
        block = model.blocks[i]
        kind = element_type(block.element)
        centre = element_centres(builder.nodes, block.connectivity, kind)
        near = np.flatnonzero(
            tree.query(centre, distance_upper_bound=NEXT_TO_IMPLANT_MM)[0] < np.inf
        )
        if not len(near):
            continue
        stress = _element_von_mises(solution, i)[near]
        k = int(np.argmax(stress))
        per_bone[block.part] = max(per_bone.get(block.part, 0.0), float(stress[k]))
        if best is None or stress[k] > best["von_mises_MPa"]:
            best = {
                "bone": block.part,
                "region": block.region,
                "element": int(block.ids[near[k]]),
                "von_mises_MPa": float(stress[k]),
                "position_mm": element_centres(
                    position, block.connectivity[near[k] : near[k] + 1], kind
                )[0].tolist(),
            }
    if best is None:
        return None
    return {
        "within_mm": NEXT_TO_IMPLANT_MM,
        "peak": best,
        "peak_by_bone_MPa": dict(sorted(per_bone.items())),
    }


def equilibrium_error(model, solution: Solution) -> float:
    """Return |applied + reactions| / |applied| of the last step (0: in equilibrium)."""
    applied = np.zeros(3)
    for load in model.steps[-1].loads:
        applied += load.forces.sum(axis=0)
    reactions = np.asarray(solution.reaction_forces).sum(axis=0)
    scale = max(
        float(np.linalg.norm(applied)), float(np.abs(solution.reaction_forces).sum()) / 2, 1e-12
    )
    return float(np.linalg.norm(applied + reactions) / scale)


def evaluate(built, solution: Solution, artefacts: ArtefactFilter | None = None) -> dict[str, Any]:
    """Return evaluation.json's data for `solution` of the model `built` (see the module)."""
    artefacts = artefacts or ArtefactFilter()
    axis = np.asarray(built.builder.frame.distal)
    forces = joint_forces(built, solution)
    joints = {
        f"{a}-{b}": {
            "force_N": np.asarray(v["force"]).tolist(),
            "magnitude_N": float(np.linalg.norm(v["force"])),
            "axial_N": float(np.asarray(v["force"]) @ axis),
            "parts_N": {k: np.asarray(f).tolist() for k, f in v["parts"].items()},
        }
        for (a, b), v in sorted(forces.items())
    }
    record = {
        "schema_version": SCHEMA_VERSION,
        "load_case": built.load_case,
        "forearm_axis": axis.tolist(),
        "joint_forces": joints,
        "load_share": {
            k: v["percent"] for k, v in load_shares(built, solution, forces, axis).items()
        },
        "load_share_detail": load_shares(built, solution, forces, axis),
        "equilibrium_error": equilibrium_error(built.model, solution),
        "solver": {
            "name": solution.solver,
            "version": solution.version,
            "increments": len(solution.increments),
            "converged": all(i.converged for i in solution.increments),
            "newton_iterations": int(sum(i.iterations for i in solution.increments)),
            "diagnostics": dict(solution.diagnostics),
        },
    }
    implant = implant_stress(built, solution, artefacts)
    if implant is not None:
        record["implant"] = implant
    return record


def summary_line(evaluation: Mapping[str, Any]) -> str:
    """Return one line of an evaluation: solver, equilibrium, load shares, implant peak."""
    solver = evaluation["solver"]
    parts = [
        f"solved by {solver['name']} {solver['version']} in {solver['increments']} "
        f"increment(s), equilibrium error {evaluation['equilibrium_error']:.2%}"
    ]
    for group, shares in evaluation["load_share"].items():
        parts.append(group + " " + "/".join(f"{k} {v:.0f}%" for k, v in shares.items()))
    if "implant" in evaluation:
        peak = evaluation["implant"]["peak_von_mises_MPa"]
        parts.append(f"implant peak {peak['raw']:.0f} MPa raw, {peak['filtered']:.0f} filtered")
    return "; ".join(parts)
