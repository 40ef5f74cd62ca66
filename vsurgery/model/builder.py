"""Assemble meshed bodies into one FE model, and name everything in it.

A `ModelBuilder` holds the bodies of a construct in one node numbering (bones, their
cartilage layers, plates and screws), and builds the solver-neutral `FEModel` from what is
added to it by name: node sets, surfaces, spring sets, rigid connectors, ties, contact
pairs, local frames, boundary conditions and loads. Joint models and load cases work
through it with bones, landmarks, axes and surface patches, never with node numbers:

    builder.fix(builder.end_nodes("radius", "proximal", 3.0))
    builder.slide(builder.end_nodes("mc3", "distal", 5.0), builder.axis("mc3"))
    builder.force("mc3-grip", builder.end_nodes("mc3", "distal", 5.0), -53.2 * builder.axis("mc3"))

Every name says what the thing is: element blocks ``lunate-cortical``,
``lunate-cancellous``, ``lunate-cartilage-radius``, ``dorsal-spider``; node sets and
surfaces after their body (``lunate``, ``lunate-surface``); pairs after their joint
(``radius-lunate-contact``), ligaments by abbreviation (``RSC``). Units: mm, N, MPa.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import trimesh

from vsurgery.errors import ModelError
from vsurgery.fe.model import (
    Boundary,
    ContactPair,
    ElementBlock,
    FEModel,
    Interaction,
    Material,
    NodalLoad,
    NodeSet,
    RigidConnectors,
    Section,
    SpringSet,
    Step,
    Surface,
    Tie,
    Transform,
)
from vsurgery.geometry.collision import closest_points
from vsurgery.geometry.transforms import unit
from vsurgery.model.cartilage import C3D15, CartilageMesh
from vsurgery.model.parts import MeshedPart

#: Wedge face S2, the top of a cartilage layer.
TOP_FACE = 1


@dataclass(frozen=True, eq=False)
class Body:
    """A meshed body in the model's numbering.

    name : the body (``lunate``, ``lunate-cartilage-radius``, ``dorsal-spider``)
    kind : ``bone``, ``cartilage``, ``plate`` or ``screw``
    bone : the bone it belongs to and moves with (itself for a bone; "" for an implant)
    nodes : (n,) int, the model's node indices of the body's nodes
    faces : (f, 6) int, model node indices of its boundary faces (corners, mid-sides),
        outward; for a cartilage layer its top
    face_elements, face_index : (f,) int, the model's element and face index of each
    """

    name: str
    kind: str
    bone: str
    nodes: np.ndarray
    faces: np.ndarray
    face_elements: np.ndarray
    face_index: np.ndarray


@dataclass
class _Spring:
    """What model.json says of a spring set beyond its curve."""

    kind: str
    details: dict[str, Any] = field(default_factory=dict)


class ModelBuilder:
    """The FE model of a construct while it is being built (see the module)."""

    def __init__(self, construct: Any, materials: Mapping[str, Material]) -> None:
        self.construct = construct
        self.materials = dict(materials)  # by tissue
        self.bodies: dict[str, Body] = {}
        #: the meshed parts by body name, in their own numbering (unmoved)
        self.parts: dict[str, MeshedPart] = {}
        #: bone -> the rigid motion (4, 4) it was moved by (`move`)
        self.pose: dict[str, np.ndarray] = {}
        self._coordinates: list[np.ndarray] = []
        self.n_nodes = 0
        self.blocks: list[ElementBlock] = []
        self._block_tissue: list[str] = []
        self.n_elements = 0
        self.node_sets: dict[str, np.ndarray] = {}
        self.surfaces: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.springs: list[SpringSet] = []
        self.spring_notes: dict[str, _Spring] = {}
        self.connectors: list[RigidConnectors] = []
        self.connector_notes: dict[str, dict[str, Any]] = {}
        self.ties: list[Tie] = []
        self.interactions: dict[str, Interaction] = {}
        self.contacts: list[ContactPair] = []
        self.boundaries: list[Boundary] = []
        self.loads: list[NodalLoad] = []
        self.transforms: list[Transform] = []
        self.load_notes: list[dict[str, Any]] = []
        self.boundary_notes: list[dict[str, Any]] = []
        #: bone -> its boundary faces (indices into its body's faces) under cartilage
        self.covered: dict[str, np.ndarray] = {}
        self._surface_meshes: dict[str, trimesh.Trimesh] = {}

    # -- assembly ----------------------------------------------------------------------
    @property
    def nodes(self) -> np.ndarray:
        """(n, 3) float, mm, every node so far."""
        if len(self._coordinates) != 1:
            self._coordinates = [np.vstack(self._coordinates or [np.zeros((0, 3))])]
        return self._coordinates[0]

    def _new_nodes(self, coordinates: np.ndarray) -> np.ndarray:
        first = self.n_nodes
        self._coordinates.append(np.asarray(coordinates, dtype=np.float64))
        self.n_nodes += len(coordinates)
        return np.arange(first, self.n_nodes)

    def _block(
        self, name: str, element: str, connectivity: np.ndarray, part: str, region: str
    ) -> int:
        """Add an element block; return the global index of its first element."""
        first = self.n_elements
        ids = np.arange(first + 1, first + len(connectivity) + 1)
        self.blocks.append(
            ElementBlock(name, element, connectivity, ids, part=part, region=region)
        )
        self._block_tissue.append(region)
        self.n_elements += len(connectivity)
        return first

    def add_part(self, part: MeshedPart, bone: str = "") -> Body:
        """Add a meshed bone, plate or screw: one block per region (``lunate-cortical``,
        ``lunate-cancellous``; a plate's or screw's block is its name)."""
        if part.name in self.bodies:
            raise ModelError(f"two bodies are called {part.name!r}")
        nodes = self._new_nodes(part.nodes)
        first_of = np.zeros(len(part.elements), dtype=np.int64)
        for index, region in enumerate(part.regions):
            chosen = np.flatnonzero(part.region == index)
            if not len(chosen):
                continue
            block = part.name if len(part.regions) == 1 else f"{part.name}-{region}"
            first = self._block(block, "C3D10", nodes[part.elements[chosen]], part.name, region)
            first_of[chosen] = first + np.arange(len(chosen))
        elements, faces = part.boundary
        body = Body(
            part.name,
            part.kind,
            part.name if part.kind == "bone" else bone,
            nodes,
            nodes[part.boundary_nodes],
            first_of[elements],
            faces,
        )
        self.bodies[part.name] = body
        self.parts[part.name] = part
        self.node_sets[part.name] = nodes
        self.surfaces[f"{part.name}-surface"] = (body.face_elements, body.face_index)
        return body

    def add_cartilage(self, layer: CartilageMesh) -> Body:
        """Add a cartilage layer on its (already added) bone: its bottom shares the bone's
        nodes; its top is the surface ``{name}-top``."""
        bone = self.bodies[layer.layer.bone]
        own = self._new_nodes(layer.nodes)
        numbering = np.concatenate([bone.nodes, own])
        connectivity = numbering[layer.elements]
        first = self._block(layer.name, "C3D15", connectivity, layer.name, "cartilage")
        top_elements = first + layer.top
        pattern = list(C3D15.faces[TOP_FACE])
        body = Body(
            layer.name,
            "cartilage",
            bone.name,
            np.unique(connectivity),
            connectivity[layer.top][:, pattern],
            top_elements,
            np.full(len(top_elements), TOP_FACE),
        )
        self.covered[bone.name] = np.union1d(
            self.covered.get(bone.name, np.zeros(0, dtype=np.int64)), layer.base_faces
        )
        self.bodies[layer.name] = body
        self.node_sets[layer.name] = body.nodes
        self.surfaces[f"{layer.name}-top"] = (body.face_elements, body.face_index)
        return body

    # -- lookups for joint models and load cases ----------------------------------------
    @property
    def frame(self):
        """The anatomical frame of the construct (`vsurgery.anatomy.AnatomicalFrame`)."""
        return self.construct.frame

    @property
    def bones(self) -> tuple[str, ...]:
        """The bones in the model."""
        return tuple(b.name for b in self.bodies.values() if b.kind == "bone")

    def body(self, name: str) -> Body:
        """Return the body called `name`, or raise `ModelError` listing the bodies."""
        if name not in self.bodies:
            raise ModelError(f"the model has no {name!r}; it has {', '.join(sorted(self.bodies))}")
        return self.bodies[name]

    def landmarks(self, bone: str):
        """Return `bone`'s landmarks where the bone is in the model (after surgery, in the
        load case's pose)."""
        self.body(bone)
        return self.construct.landmarks(bone).transformed(self.pose.get(bone, np.eye(4)))

    def direction(self, bone: str, name: str) -> np.ndarray:
        """Return the anatomical direction `name` (``dorsal``, ``distal``, ...) as `bone` now
        sees it: the frame's axis turned with the bone's pose, (3,) unit."""
        return self.pose.get(bone, np.eye(4))[:3, :3] @ self.frame.axis(name)

    def original(self, bone: str) -> trimesh.Trimesh:
        """Return `bone`'s surface before surgery where the model has it (after surgery and
        in the load case's pose), mm."""
        surface = self.construct.original(bone)
        return surface.copy().apply_transform(self.pose[bone]) if bone in self.pose else surface

    def joint_patch(self, joint, bone: str) -> trimesh.Trimesh:
        """Return `bone`'s joint surface of `joint` (`vsurgery.anatomy.Joint`) where the
        model has the bone, mm."""
        faces = np.asarray(joint.surface(bone).faces)
        return self.original(bone).submesh([faces], append=True)

    def landmark(self, bone: str, name: str) -> np.ndarray:
        """Return the named landmark point of `bone`, (3,) mm, or raise `ModelError`."""
        points = self.landmarks(bone).points
        if name not in points:
            raise ModelError(
                f"{bone} has no landmark {name!r}; it has {', '.join(sorted(points)) or 'none'}"
            )
        return np.asarray(points[name])

    def axis(self, bone: str) -> np.ndarray:
        """Return `bone`'s long (primary) axis, (3,) unit, pointing distally."""
        axis = self.landmarks(bone).long_axis
        if axis is None:
            raise ModelError(f"{bone} has no long axis (it is not a long bone)")
        return np.asarray(axis)

    def surface_mesh(self, body: str) -> trimesh.Trimesh:
        """Return the boundary of `body` as a triangle surface of its corner nodes, face k
        being its k-th boundary face (mm; made once, with its search trees, until bodies
        move)."""
        if body not in self._surface_meshes:
            b = self.body(body)
            corners, faces = np.unique(b.faces[:, :3], return_inverse=True)
            self._surface_meshes[body] = trimesh.Trimesh(
                self.nodes[corners], faces.reshape(-1, 3), process=False
            )
        return self._surface_meshes[body]

    def move(self, bone: str, transform: np.ndarray) -> None:
        """Move `bone` rigidly by `transform` (4, 4), with every body that moves with it
        (its cartilage, and the implants whose seat it is: `Body.bone`)."""
        nodes = self.nodes
        moving = np.unique(
            np.concatenate([b.nodes for b in self.bodies.values() if b.bone == bone])
        )
        nodes[moving] = trimesh.transform_points(nodes[moving], transform)
        self.pose[bone] = transform @ self.pose.get(bone, np.eye(4))
        self._surface_meshes.clear()

    def end_nodes(self, bone: str, end: str, length: float) -> str:
        """Return the node set (named ``{bone}-{end}-end``) of `bone`'s nodes within `length`
        mm of its `end` (``proximal`` or ``distal``) along its long axis."""
        if end not in ("proximal", "distal"):
            raise ModelError(f"end {end!r}: expected 'proximal' or 'distal'")
        axis = self.axis(bone)
        b = self.body(bone)
        along = self.nodes[b.nodes] @ axis
        chosen = (
            along <= along.min() + length if end == "proximal" else along >= along.max() - length
        )
        return self.node_set(f"{bone}-{end}-end", b.nodes[chosen])

    def patch(
        self,
        bone: str,
        direction: np.ndarray,
        cone_deg: float = 45.0,
        name: str | None = None,
        uncovered: bool = True,
    ) -> str:
        """Return a surface (named ``{bone}-{name}``) of `bone`'s boundary faces whose
        outward normal lies within `cone_deg` of `direction` and which are the outermost in
        that direction (seen from it), leaving out those under cartilage if `uncovered`."""
        b = self.body(bone)
        direction = unit(direction)
        corners = self.nodes[b.faces[:, :3]]
        normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        chosen = normals @ direction >= np.cos(np.radians(cone_deg))
        if uncovered:
            chosen[self.covered.get(bone, np.zeros(0, dtype=np.int64))] = False
        if not chosen.any():
            raise ModelError(f"{bone}: no surface faces toward {np.round(direction, 3).tolist()}")
        label = f"{bone}-{name or 'patch'}"
        self.surfaces[label] = (b.face_elements[chosen], b.face_index[chosen])
        return label

    def faces_near(self, body: str, target: trimesh.Trimesh, distance: float) -> np.ndarray:
        """Return the indices of `body`'s boundary faces whose centre lies within `distance`
        mm of the surface `target`."""
        b = self.body(body)
        centres = self.nodes[b.faces[:, :3]].mean(axis=1)
        near = closest_points(target, centres, distance)
        return np.flatnonzero(near.distance <= distance)

    def face_surface(self, name: str, body: str, faces: np.ndarray) -> str:
        """Add the surface `name` made of `body`'s boundary faces `faces` (indices)."""
        b = self.body(body)
        faces = np.asarray(faces)
        if not len(faces):
            raise ModelError(f"surface {name!r} would have no faces of {body}")
        self.surfaces[name] = (b.face_elements[faces], b.face_index[faces])
        return name

    def surface_nodes(self, surface: str) -> np.ndarray:
        """Return the model node indices on `surface`."""
        return np.unique(self._face_rows(*self._surface(surface)))

    def _surface(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        if name not in self.surfaces:
            raise ModelError(f"no surface {name!r}; surfaces: {', '.join(sorted(self.surfaces))}")
        return self.surfaces[name]

    # -- named things -----------------------------------------------------------------
    def node_set(self, name: str, nodes: Iterable[int]) -> str:
        """Add (or replace) node set `name`; return the name."""
        nodes = np.unique(
            np.asarray(list(nodes) if not isinstance(nodes, np.ndarray) else nodes, dtype=np.int64)
        )
        if not len(nodes):
            raise ModelError(f"node set {name!r} would be empty")
        self.node_sets[name] = nodes
        return name

    def tie(self, name: str, slave: str, master: str, tolerance: float) -> None:
        """Bond the nodes of surface `slave` to the faces of surface `master`."""
        self._surface(slave), self._surface(master)
        self.ties.append(Tie(name, slave, master, tolerance))

    def contact(
        self,
        name: str,
        slave: str,
        master: str,
        stiffness: float,
        friction: float,
        adjust: float,
        clearance: float | None = None,
    ) -> None:
        """Add frictional penalty contact between two surfaces (`stiffness` MPa/mm;
        `adjust` and `clearance` mm, as `ContactPair` has them)."""
        self._surface(slave), self._surface(master)
        interaction = f"{name}-behaviour"
        self.interactions[interaction] = Interaction(interaction, stiffness, friction)
        self.contacts.append(ContactPair(name, slave, master, interaction, adjust, clearance))

    def spring_set(
        self,
        name: str,
        nodes: np.ndarray,
        elongation: Sequence[float],
        force: Sequence[float],
        kind: str,
        **details: Any,
    ) -> None:
        """Add springs between node pairs `nodes` (s, 2), all on one force-elongation
        curve (mm, N), with what model.json should say of them."""
        self.springs.append(SpringSet(name, np.asarray(nodes), elongation, force))
        self.spring_notes[name] = _Spring(kind, dict(details))

    def rigid_connectors(self, name: str, nodes: np.ndarray, **details: Any) -> None:
        """Add rigid links between node pairs `nodes` (c, 2)."""
        self.connectors.append(RigidConnectors(name, np.asarray(nodes)))
        self.connector_notes[name] = dict(details)

    # -- boundary conditions and loads (for load cases) ---------------------------------
    def fix(self, nodes: str, axes: Sequence[int] = (0, 1, 2)) -> None:
        """Hold node set `nodes` in place along `axes` (0, 1, 2 = x, y, z)."""
        self._require_set(nodes)
        self.boundaries.append(Boundary(nodes, tuple(axes), 0.0))
        self.boundary_notes.append({"nodes": nodes, "kind": "fixed", "axes": list(axes)})

    def slide(self, nodes: str, axis: np.ndarray) -> None:
        """Let node set `nodes` move only along `axis`: held in the two directions across
        it, through a local frame whose first axis is `axis` (``*TRANSFORM``)."""
        self._require_set(nodes)
        x = unit(axis)
        helper = np.eye(3)[int(np.argmin(np.abs(x)))]
        y = unit(np.cross(x, helper))
        z = np.cross(x, y)
        self.transforms.append(Transform(f"{nodes}-frame", nodes, np.vstack([x, y, z])))
        self.boundaries.append(Boundary(nodes, (1, 2), 0.0))
        self.boundary_notes.append(
            {"nodes": nodes, "kind": "slides along an axis", "axis": x.tolist()}
        )

    def force(self, name: str, target: str, vector: np.ndarray) -> None:
        """Apply the total force `vector` (3,) N to `target`: a surface (spread over its
        faces by area, as a uniform traction) or a node set (shared equally)."""
        vector = np.asarray(vector, dtype=np.float64)
        if target in self.surfaces:
            nodes, weights = self._traction_weights(target)
        else:
            self._require_set(target)
            nodes = self.node_sets[target]
            weights = np.full(len(nodes), 1.0 / len(nodes))
        self.loads.append(NodalLoad(name, nodes, weights[:, None] * vector[None, :]))
        self.load_notes.append(
            {
                "name": name,
                "on": target,
                "force_N": vector.tolist(),
                "magnitude_N": float(np.linalg.norm(vector)),
            }
        )

    def _traction_weights(self, surface: str) -> tuple[np.ndarray, np.ndarray]:
        """Return (nodes, share of the total) of a uniform traction on a surface of 6-node
        triangles: each face's share is its area's, carried by its mid-side nodes alone
        (a quadratic triangle's consistent loads: 0 at the corners, 1/3 at each mid-side)."""
        elements, faces = self._surface(surface)
        rows = self._face_rows(elements, faces)
        corners = self.nodes[rows[:, :3]]
        area = 0.5 * np.linalg.norm(
            np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
        )
        share = np.repeat(area / area.sum() / 3.0, 3)
        nodes, inverse = np.unique(rows[:, 3:].ravel(), return_inverse=True)
        return nodes, np.bincount(inverse, weights=share)

    def _face_rows(self, elements: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """Return the (f, 6) node rows of element faces (tet or wedge faces of 6 nodes)."""
        rows = np.zeros((len(elements), 6), dtype=np.int64)
        starts = np.array([int(b.ids[0]) - 1 for b in self.blocks])
        block_of = np.searchsorted(starts, elements, side="right") - 1
        for b in np.unique(block_of):
            block, chosen = self.blocks[b], np.flatnonzero(block_of == b)
            for face in np.unique(faces[chosen]):
                on = chosen[faces[chosen] == face]
                pattern = list(block.type.faces[face])
                if len(pattern) != 6:
                    raise ModelError(f"face S{face + 1} of {block.name} is not a 6-node triangle")
                rows[on] = block.connectivity[elements[on] - starts[b]][:, pattern]
        return rows

    def _require_set(self, name: str) -> None:
        if name not in self.node_sets:
            raise ModelError(
                f"no node set {name!r}; node sets: {', '.join(sorted(self.node_sets))}"
            )

    # -- the model ----------------------------------------------------------------------
    def model(self, step: Step, heading: str = "") -> FEModel:
        """Return the FE model of everything added, under `step` (whose boundaries and loads
        are those added here)."""
        from dataclasses import replace

        step = replace(step, boundaries=tuple(self.boundaries), loads=tuple(self.loads))
        used = sorted(set(self._block_tissue))
        materials = [self.materials[t] for t in used]
        sections = [
            Section(block.name, self.materials[tissue].name)
            for block, tissue in zip(self.blocks, self._block_tissue, strict=True)
        ]
        return FEModel(
            nodes=self.nodes,
            blocks=tuple(self.blocks),
            materials=tuple({m.name: m for m in materials}.values()),
            sections=tuple(sections),
            steps=(step,),
            node_sets=tuple(NodeSet(n, v) for n, v in self.node_sets.items()),
            surfaces=tuple(Surface(n, e, f) for n, (e, f) in self.surfaces.items()),
            springs=tuple(self.springs),
            connectors=tuple(self.connectors),
            ties=tuple(self.ties),
            interactions=tuple(self.interactions.values()),
            contacts=tuple(self.contacts),
            transforms=tuple(self.transforms),
            heading=heading,
        )
