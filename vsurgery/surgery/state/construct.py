"""The surgical construct: the bones after surgery, their cartilage, ligaments, implants and
fused blocks, and the record of every step that made it.

A `Construct` starts from an `Anatomy` (`Construct.from_anatomy`) and each surgical step
returns a new one (`Construct.after`); nothing is changed in place. The anatomy stays the
pre-operative reference: a bone's landmarks after surgery are the anatomy's, moved by the
bone's `poses` entry (the rigid motion the surgery gave it).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np
import trimesh

from vsurgery.errors import SurgeryError
from vsurgery.surgery.state.cartilage import (
    CartilageLayer,
    CartilageSpec,
    cartilage_layers,
    layers_summary,
)
from vsurgery.surgery.state.implant import Implant
from vsurgery.surgery.state.ligaments import Ligament


@dataclass(frozen=True)
class FusedBlock:
    """Bones fused into one block (for reports and load sharing)."""

    name: str
    bones: tuple[str, ...]


@dataclass(frozen=True)
class StepRecord:
    """What one step did: its name and resolved parameters, a one-line `summary`,
    `details` (plain data: volumes removed, angles, screw lengths, ...), and the bones it
    took out of the construct (`removed`, whatever the step: construct.json shows them
    gone from the bones)."""

    index: int
    step: str
    parameters: Mapping[str, Any]
    summary: str
    details: Mapping[str, Any] = field(default_factory=dict)
    removed: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Return the record as plain data (for construct.json)."""
        return {
            "index": self.index,
            "step": self.step,
            "parameters": dict(self.parameters),
            "summary": self.summary,
            "details": dict(self.details),
        }


#: The reference study's cartilage (`CartilageSpec.thick`, 0.8 mm at a wrist's radiocarpal
#: joints; `thin`, 0.7 mm, at the others) where the joint space holds two layers, half of
#: it where it does not (gap-limited).
DEFAULT_CARTILAGE = CartilageSpec()


def _frozen_map(value: Mapping) -> MappingProxyType:
    return MappingProxyType(dict(value))


@dataclass(frozen=True)
class Construct:
    """The state of a surgery.

    anatomy : the pre-operative `vsurgery.anatomy.Anatomy`.
    bones : bone name to its surface after surgery (closed trimesh, mm); an excised bone is
        absent. The meshes are shared: copy one before changing it.
    poses : bone name to the rigid transform (4, 4) the surgery moved it by.
    cartilage : the cartilage layers still in place.
    ligaments : the ligaments still attached.
    implants : the implants placed, in order.
    fused : the fused blocks.
    history : one `StepRecord` per step performed.
    checks : the `CheckTable` of the finished construct (None until checked).
    cartilage_spec : how the cartilage was made (None: none was), so that a step that
        moves a bone can fit the cartilage of its joints to them again.
    """

    anatomy: Any
    bones: Mapping[str, trimesh.Trimesh]
    poses: Mapping[str, np.ndarray]
    cartilage: tuple[CartilageLayer, ...] = ()
    ligaments: tuple[Ligament, ...] = ()
    implants: tuple[Implant, ...] = ()
    fused: tuple[FusedBlock, ...] = ()
    history: tuple[StepRecord, ...] = ()
    checks: Any = None
    cartilage_spec: CartilageSpec | None = None
    _originals: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bones", _frozen_map(self.bones))
        object.__setattr__(self, "poses", _frozen_map(self.poses))

    @classmethod
    def from_anatomy(
        cls,
        anatomy,
        cartilage: CartilageSpec | None = DEFAULT_CARTILAGE,
        ligaments: Iterable[Ligament] = (),
    ) -> Construct:
        """Return the pre-operative construct of `anatomy`: its bones, the cartilage layers
        of its joints as `cartilage` specifies (None: none), and `ligaments`."""
        meshes = anatomy.meshes()
        if cartilage is not None:
            cartilage = cartilage.for_region(anatomy.region)
        layers = cartilage_layers(anatomy, cartilage) if cartilage is not None else ()
        kept = tuple(lig for lig in ligaments if all(b in meshes for b in lig.bones))
        return cls(
            anatomy=anatomy,
            bones=meshes,
            poses={name: np.eye(4) for name in meshes},
            cartilage=layers,
            ligaments=kept,
            cartilage_spec=cartilage,
        )

    # -- lookups -------------------------------------------------------------------------
    @property
    def frame(self):
        """The anatomical frame (`vsurgery.anatomy.AnatomicalFrame`)."""
        return self.anatomy.frame

    def mesh(self, bone: str, purpose: str = "") -> trimesh.Trimesh:
        """Return `bone`'s surface after surgery, or raise `SurgeryError` saying why it is
        not there (never in the anatomy, or excised by which step) and what needed it."""
        if bone in self.bones:
            return self.bones[bone]
        need = f"{purpose} needs {bone}, but " if purpose else ""
        for record in reversed(self.history):
            if bone in record.removed:
                raise SurgeryError(
                    f"{need}{bone} was removed by step {record.index} ({record.summary})"
                )
        close = difflib.get_close_matches(bone, list(self.anatomy.names), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SurgeryError(
            f"{need}{bone!r} is not in the anatomy{hint}; bones: {', '.join(self.bones) or 'none'}"
        )

    def require(self, bones: Iterable[str], purpose: str) -> None:
        """Raise `SurgeryError` unless every bone of `bones` is present, naming `purpose`."""
        for bone in bones:
            self.mesh(bone, purpose)

    def landmarks(self, bone: str):
        """Return `bone`'s landmarks after surgery: the anatomy's, moved with the bone."""
        self.mesh(bone)
        return self.anatomy.bone(bone).landmarks.transformed(self.poses[bone])

    def original(self, bone: str) -> trimesh.Trimesh:
        """Return `bone`'s pre-operative surface moved by its pose: the surface before any
        reaming or drilling, where the bone is now (built once per construct)."""
        if bone not in self._originals:
            mesh = self.anatomy.bone(bone).mesh.copy().apply_transform(self.poses[bone])
            self._originals[bone] = mesh
        return self._originals[bone]

    def block_of(self, bone: str) -> FusedBlock | None:
        """Return the fused block `bone` belongs to, if any."""
        return next((b for b in self.fused if bone in b.bones), None)

    def fused_with(self, bone: str) -> tuple[str, ...]:
        """Return the bones fused with `bone`, itself included (just itself if unfused)."""
        block = self.block_of(bone)
        return block.bones if block else (bone,)

    def cartilage_of(self, bone: str) -> tuple[CartilageLayer, ...]:
        """Return the cartilage layers bonded to `bone`."""
        return tuple(layer for layer in self.cartilage if layer.bone == bone)

    def moving_cartilage(self) -> tuple[CartilageLayer, ...]:
        """Return the cartilage layers of joints that keep moving: the facing bone is there
        and not fused with the layer's own (cartilage facing an excised bone articulates no
        more). No implant may enter them."""
        return tuple(
            layer
            for layer in self.cartilage
            if layer.facing in self.bones and layer.facing not in self.fused_with(layer.bone)
        )

    # -- change ------------------------------------------------------------------------
    def after(
        self,
        step: str,
        parameters: Mapping[str, Any],
        summary: str,
        details: Mapping[str, Any] | None = None,
        **changes: Any,
    ) -> Construct:
        """Return the construct with `changes` (fields) applied and the step recorded."""
        kept = changes.get("bones", self.bones)
        record = StepRecord(
            index=len(self.history) + 1,
            step=step,
            parameters=dict(parameters),
            summary=summary,
            details=dict(details or {}),
            removed=tuple(name for name in self.bones if name not in kept),
        )
        return replace(self, history=(*self.history, record), **changes)

    def with_bones(self, bones: Mapping[str, trimesh.Trimesh]) -> dict[str, trimesh.Trimesh]:
        """Return the bone table with `bones` replacing those of the same name."""
        return {**self.bones, **bones}

    def moved(self, transform: np.ndarray) -> Construct:
        """Return the whole construct moved by the rigid `transform` (4, 4): anatomy, bones,
        cartilage, ligaments and implants together (a pose of the wrist, or a test that
        nothing depends on where the construct is)."""
        inverse = np.linalg.inv(transform)
        anatomy = replace(
            self.anatomy,
            bones=tuple(b.transformed(transform) for b in self.anatomy.bones),
            frame=self.anatomy.frame.transformed(transform),
        )
        return replace(
            self,
            anatomy=anatomy,
            bones={n: m.copy().apply_transform(transform) for n, m in self.bones.items()},
            poses={n: transform @ p @ inverse for n, p in self.poses.items()},
            cartilage=tuple(layer.moved(transform) for layer in self.cartilage),
            ligaments=tuple(lig.transformed(transform) for lig in self.ligaments),
            implants=tuple(implant.moved(transform) for implant in self.implants),
            checks=None,
        )

    def summary(self) -> dict[str, Any]:
        """Return the construct as plain data: bones with volumes, cartilage, ligaments,
        implants, fused blocks and the history of steps (for construct.json)."""
        return {
            "anatomy": dict(self.anatomy.metadata),
            "frame": {
                "origin": self.frame.origin.tolist(),
                "distal": self.frame.distal.tolist(),
                "radial": self.frame.radial.tolist(),
                "dorsal": self.frame.dorsal.tolist(),
                "side": self.frame.side,
            },
            "bones": {
                name: {
                    "volume_mm3": round(float(mesh.volume), 2),
                    "triangles": len(mesh.faces),
                    "moved": not np.allclose(self.poses[name], np.eye(4)),
                }
                for name, mesh in self.bones.items()
            },
            "fused": [{"name": b.name, "bones": list(b.bones)} for b in self.fused],
            "cartilage": layers_summary(self.cartilage, self.bones),
            "ligaments": [lig.to_dict(self.bones) for lig in self.ligaments],
            "implants": [implant.to_dict() for implant in self.implants],
            "steps": [record.to_dict() for record in self.history],
            "checks": None if self.checks is None else self.checks.to_dict(),
        }
