"""Hold a patient's bones (or the shipped wrist): the immutable `Anatomy` and its `Bone`s.

An `Anatomy` is named bones, each a closed, outward-oriented triangle surface in mm in one
frame, with its landmarks; the anatomical frame (distal, radial, dorsal; right or left); the
joints between the bones; the anatomical region it is (`vsurgery.plugins.types.Region`: its
bones' order, long bones, joint kinds), provenance metadata and the import log. Every
operation returns a new anatomy and leaves the old one as it was::

    wrist = load_anatomy("wrist", registry)
    lunate = wrist.bone("lunate").landmarks.centroid
    moved = wrist.transform_bone("lunate", rotation_about(wrist.frame.radial, 10.0, lunate))
    without = moved.without_bone("scaphoid")          # its joints go with it
    wrist.joint("lunate", "capitate").surface("lunate").faces   # faces that carry cartilage

The dataclasses here hold numpy arrays, so they compare (and hash) by identity.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
import trimesh

from vsurgery.anatomy.frame import AnatomicalFrame, Side, image_frame
from vsurgery.anatomy.frozen import read_only
from vsurgery.anatomy.joints import (
    MAX_ANGLE_DEG,
    MAX_GAP_MM,
    MIN_AREA_MM2,
    Joint,
    find_joints,
    sort_joints,
)
from vsurgery.anatomy.landmarks import Landmarks, measure, principal_axes
from vsurgery.errors import AnatomyError
from vsurgery.plugins.types import Region

#: What a bone's name looks like: ``lunate``, ``mc3``, ``distal-femur``.
BONE_NAME = re.compile(r"^[a-z][a-z0-9]*(?:-[a-z0-9]+)*$")


def bone_name(spelling: str, region: Region | None) -> str | None:
    """Return the bone's name that `spelling` (a file's stem, a label) means in `region`
    (one of its `Region.bones` names itself; others its `Region.name_bone` reads), or
    None if it names none. Without a region, or one that names bones as they are spelt:
    the spelling in lower case with its separators (space, ``_``, ``.``) as ``-``, if that
    is a bone's name (``Block_A`` is ``block-a``)."""
    if region is not None and spelling in region.bones:
        return spelling
    if region is not None and region.name_bone is not None:
        return region.name_bone(spelling)
    name = "-".join(w for w in re.split(r"[\s\-_.]+", spelling.strip().lower()) if w)
    return name if BONE_NAME.match(name) else None


def bone_names(region: Region | None) -> str:
    """Return the names `region` gives its bones, for a message."""
    if region is None or not region.bones:
        return "lower-case words joined by '-'"
    return ", ".join(region.bones)


@dataclass(frozen=True)
class Note:
    """One line of an anatomy's log: what an importer or a check found or repaired.

    `kind` is ``info``, ``repair`` (the surface was changed, say how) or ``warning``.
    """

    kind: str
    message: str
    bone: str | None = None

    def __str__(self) -> str:
        where = f"{self.bone}: " if self.bone else ""
        return f"[{self.kind}] {where}{self.message}"


@dataclass(frozen=True, eq=False, kw_only=True)
class Bone:
    """One bone: canonical `name`, closed outward surface (`vertices` (n, 3) float, mm;
    `faces` (m, 3) int) and its `landmarks`. The arrays are read-only."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    landmarks: Landmarks

    def __post_init__(self) -> None:
        if not BONE_NAME.match(self.name):
            raise AnatomyError(
                f"bone name {self.name!r}: expected lower-case words joined by '-' "
                "(an importer maps the spellings it reads to its region's names)"
            )
        object.__setattr__(self, "vertices", read_only(self.vertices, np.float64))
        object.__setattr__(self, "faces", read_only(self.faces, np.int64))

    @cached_property
    def mesh(self) -> trimesh.Trimesh:
        """The surface as a trimesh (shared and read-only: `.copy()` it to change it)."""
        return trimesh.Trimesh(vertices=self.vertices, faces=self.faces, process=False)

    @property
    def volume(self) -> float:
        """Enclosed volume, mm^3."""
        return float(self.mesh.volume)

    def transformed(self, transform: np.ndarray) -> Bone:
        """Return this bone moved by a proper rigid `transform` (4, 4); landmarks follow."""
        transform = np.asarray(transform, dtype=np.float64)
        rotation = transform[:3, :3]
        if not (
            np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6)
            and np.linalg.det(rotation) > 0
        ):
            raise AnatomyError(
                f"{self.name}: a bone moves only by a proper rigid transform (rotation and "
                "translation); mirror a whole anatomy with Anatomy.mirrored()"
            )
        return self._moved(transform)

    def _moved(self, transform: np.ndarray) -> Bone:
        # A reflection turns the winding inside out: reverse it to keep normals outward.
        faces = self.faces if np.linalg.det(transform[:3, :3]) > 0 else self.faces[:, ::-1]
        return Bone(
            name=self.name,
            vertices=trimesh.transform_points(self.vertices, transform),
            faces=faces,
            landmarks=self.landmarks.transformed(transform),
        )


@dataclass(frozen=True)
class JointSettings:
    """How joints are found: largest gap (mm), largest facing angle (deg), least patch area
    on each bone (mm^2). See `vsurgery.anatomy.joints`."""

    max_gap: float = MAX_GAP_MM
    max_angle: float = MAX_ANGLE_DEG
    min_area: float = MIN_AREA_MM2


@dataclass(frozen=True, eq=False, kw_only=True)
class Anatomy:
    """Named bones in one frame (mm), the anatomical frame, joints, region, metadata and log.

    Build one with `Anatomy.from_surfaces` (an importer does); change it with the methods
    below, each of which returns a new anatomy. `region` (None: a region the core knows
    nothing of) orders the bones and names the joints' kinds; the metadata's ``region`` is
    its name.
    """

    bones: tuple[Bone, ...]
    frame: AnatomicalFrame
    joints: tuple[Joint, ...] = ()
    joint_settings: JointSettings = JointSettings()
    region: Region | None = None
    metadata: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    log: tuple[Note, ...] = ()

    def __post_init__(self) -> None:
        names = [b.name for b in self.bones]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise AnatomyError(f"anatomy: bone(s) given twice: {', '.join(duplicated)}")
        metadata = dict(self.metadata)
        if self.region is not None:
            # The region's bones in its order; others after them as given (stable sort).
            ordered = sorted(self.bones, key=lambda b: self.region.order(b.name))
            object.__setattr__(self, "bones", tuple(ordered))
            metadata["region"] = self.region.name
        object.__setattr__(self, "metadata", MappingProxyType(metadata))
        object.__setattr__(self, "log", tuple(self.log))

    # -- building ----------------------------------------------------------------------
    @classmethod
    def from_surfaces(
        cls,
        surfaces: Mapping[str, trimesh.Trimesh],
        *,
        side: Side | None = None,
        frame: AnatomicalFrame | None = None,
        joint_settings: JointSettings = JointSettings(),
        metadata: Mapping[str, Any] | None = None,
        log: Iterable[Note] = (),
        points: Mapping[str, Mapping[str, np.ndarray]] | None = None,
        joints: Iterable[Joint] | None = None,
        region: Region | None = None,
    ) -> Anatomy:
        """Return the anatomy of checked, closed, outward `surfaces` (name to mesh, mm) of
        `region`.

        Measures each bone's landmarks, reads the frame with the region's `Region.frame`
        (unless `frame` is given; `side` overrides the side read from the bones), and finds
        the joints. `points` adds named landmark points per bone (a radial styloid an
        importer knows). `joints`, if given, are the joints among exactly these surfaces
        found with `joint_settings` (an importer that ships them prebuilt, checked by its
        tests): they are not searched.
        """
        raw = {name: principal_axes(mesh, name) for name, mesh in surfaces.items()}
        log = list(log)
        long_bones = () if region is None else region.long_bones
        if frame is None:
            try:
                if region is None or region.frame is None:
                    raise AnatomyError(
                        "anatomical frame: the anatomy's region reads none from its bones"
                    )
                frame = region.frame(
                    {n: r[0] for n, r in raw.items()},
                    {n: r[1][0] for n, r in raw.items() if n in long_bones},
                    side=side,
                )
            except AnatomyError as exc:
                # Too few bones to tell the directions: keep going on an assumed frame, and
                # say so (it only orients pictures and long axes until the user gives one).
                frame = image_frame(np.mean([r[0] for r in raw.values()], axis=0), side or "right")
                log.append(Note("warning", f"{exc}; assumed distal +z, radial +x, dorsal +y"))
        points = points or {}
        bones = []
        for name, mesh in surfaces.items():
            landmarks = _measured(mesh, name, frame, region)
            if name in points:
                landmarks = landmarks.with_points(**points[name])
            bones.append(
                Bone(name=name, vertices=mesh.vertices, faces=mesh.faces, landmarks=landmarks)
            )
        anatomy = cls(
            bones=tuple(bones),
            frame=frame,
            joints=() if joints is None else sort_joints(joints, region),
            joint_settings=joint_settings,
            region=region,
            metadata=metadata or {},
            log=tuple(log),
        )
        return anatomy.with_joints_recomputed() if joints is None else anatomy

    # -- lookups -----------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """Bone names in the region's order."""
        return tuple(b.name for b in self.bones)

    @property
    def side(self) -> Side:
        return self.frame.side

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __iter__(self) -> Iterator[Bone]:
        return iter(self.bones)

    def bone(self, name: str) -> Bone:
        """Return the bone called `name`, or raise `AnatomyError` naming the bones there are."""
        for bone in self.bones:
            if bone.name == name:
                return bone
        raise AnatomyError(
            f"the anatomy has no {name!r}; it has {', '.join(self.names) or 'no bones'}"
        )

    def require(self, names: Iterable[str], purpose: str) -> None:
        """Raise `AnatomyError` if any of `names` is missing, saying it is needed for
        `purpose` (``"the four-corner arthrodesis"``)."""
        missing = [n for n in names if n not in self.names]
        if missing:
            raise AnatomyError(
                f"{purpose} needs {', '.join(missing)}, missing from this anatomy "
                f"({self.metadata.get('source', 'unknown source')})"
            )

    def meshes(self) -> dict[str, trimesh.Trimesh]:
        """Return every bone's surface by name (shared, read-only meshes)."""
        return {b.name: b.mesh for b in self.bones}

    def joint(self, a: str, b: str) -> Joint:
        """Return the joint between bones `a` and `b`, or raise `AnatomyError`."""
        for joint in self.joints:
            if set(joint.bones) == {a, b}:
                return joint
        raise AnatomyError(
            f"no joint between {a} and {b} (gap over {self.joint_settings.max_gap} mm or "
            f"surfaces not facing); joints of {a}: "
            f"{', '.join(j.name for j in self.joints_of(a)) or 'none'}"
        )

    def joints_of(self, bone: str) -> tuple[Joint, ...]:
        """Return the joints that involve `bone`."""
        return tuple(j for j in self.joints if bone in j.bones)

    # -- operations (each returns a new anatomy) ---------------------------------------
    def with_bone(self, bone: Bone, note: str | None = None) -> Anatomy:
        """Return the anatomy with `bone` added or replacing the bone of its name; the
        joints of that bone are found anew. `note` goes into the log."""
        bones = tuple(bone if b.name == bone.name else b for b in self.bones)
        if bone.name not in self.names:
            bones = (*bones, bone)
        changed = replace(self, bones=bones, log=self._logged(note, bone.name))
        return changed._rejoined(bone.name)

    def with_surface(self, name: str, mesh: trimesh.Trimesh, note: str | None = None) -> Anatomy:
        """Return the anatomy with bone `name`'s surface replaced by `mesh` (closed, outward,
        mm): landmarks measured anew, extra landmark points kept, joints found anew."""
        old = self.bone(name).landmarks if name in self.names else None
        landmarks = _measured(mesh, name, self.frame, self.region)
        if old is not None:
            extra = {k: v for k, v in old.points.items() if k not in landmarks.points}
            landmarks = landmarks.with_points(**extra)
        bone = Bone(name=name, vertices=mesh.vertices, faces=mesh.faces, landmarks=landmarks)
        return self.with_bone(bone, note)

    def without_bone(self, name: str, note: str | None = None) -> Anatomy:
        """Return the anatomy without bone `name` and its joints."""
        self.bone(name)  # raises if absent
        return replace(
            self,
            bones=tuple(b for b in self.bones if b.name != name),
            joints=tuple(j for j in self.joints if name not in j.bones),
            log=self._logged(note or "removed", name),
        )

    def transform_bone(self, name: str, transform: np.ndarray, note: str | None = None) -> Anatomy:
        """Return the anatomy with bone `name` moved by a proper rigid `transform` (4, 4),
        its landmarks moved with it and its joints found anew."""
        return self.with_bone(self.bone(name).transformed(transform), note)

    def mirrored(self) -> Anatomy:
        """Return the mirror image of this anatomy (a right wrist becomes a left one) in its
        sagittal plane: the plane through the frame's origin spanned by distal and dorsal.

        Surfaces stay outward, landmarks and joints follow; the frame keeps distal and
        dorsal, and its radial axis turns to the other side.
        """
        radial = self.frame.radial
        reflection = np.eye(4)
        reflection[:3, :3] -= 2.0 * np.outer(radial, radial)
        reflection[:3, 3] = 2.0 * (radial @ self.frame.origin) * radial
        frame = AnatomicalFrame(
            origin=self.frame.origin,
            distal=self.frame.distal,
            radial=-radial,
            dorsal=self.frame.dorsal,
            side="left" if self.frame.side == "right" else "right",
        )
        return replace(
            self,
            bones=tuple(b._moved(reflection) for b in self.bones),
            frame=frame,
            metadata={**self.metadata, "mirrored": True},
            log=(*self.log, Note("info", f"mirrored into a {frame.side} {self._what}")),
        )

    def scaled(self, factor: float) -> Anatomy:
        """Return this anatomy made `factor` times larger about its frame's origin (0.9: a
        smaller patient): every length scales, the joint gaps with it; directions,
        landmark axes and the joints' patches are kept (a cohort study's size variant).
        """
        factor = float(factor)
        if not (np.isfinite(factor) and factor > 0.0):
            raise AnatomyError(f"anatomy: a scale factor must be positive, got {factor!r}")
        origin = np.asarray(self.frame.origin)

        def point(p: np.ndarray) -> np.ndarray:
            return origin + factor * (np.asarray(p) - origin)

        bones = []
        for bone in self.bones:
            marks = bone.landmarks
            landmarks = Landmarks(
                centroid=point(marks.centroid),
                inertia_axes=marks.inertia_axes,
                inertia_moments=marks.inertia_moments * factor**5,  # mm^5 of the solid
                long_axis=marks.long_axis,
                points={k: point(v) for k, v in marks.points.items()},
            )
            bones.append(replace(bone, vertices=point(bone.vertices), landmarks=landmarks))
        joints = tuple(
            replace(
                joint,
                surfaces=tuple(
                    replace(s, gap=factor * s.gap, area=factor**2 * s.area) for s in joint.surfaces
                ),
            )
            for joint in self.joints
        )
        return replace(
            self,
            bones=tuple(bones),
            joints=joints,
            metadata={**self.metadata, "scale": factor * self.metadata.get("scale", 1.0)},
            log=(*self.log, Note("info", f"scaled by {factor:g} about the frame's origin")),
        )

    def with_joints_recomputed(self, settings: JointSettings | None = None) -> Anatomy:
        """Return the anatomy with every joint found anew (with `settings` if given)."""
        settings = settings or self.joint_settings
        joints = find_joints(
            self.meshes(),
            None,
            settings.max_gap,
            settings.max_angle,
            settings.min_area,
            self.region,
        )
        return replace(self, joints=joints, joint_settings=settings)

    def _rejoined(self, name: str) -> Anatomy:
        s = self.joint_settings
        kept = [j for j in self.joints if name not in j.bones]
        pairs = [(name, other) for other in self.names if other != name]
        found = find_joints(self.meshes(), pairs, s.max_gap, s.max_angle, s.min_area, self.region)
        return replace(self, joints=sort_joints([*kept, *found], self.region))

    @property
    def _what(self) -> str:
        return "anatomy" if self.region is None else self.region.name

    def _logged(self, note: str | None, bone: str) -> tuple[Note, ...]:
        return self.log if note is None else (*self.log, Note("info", note, bone))


def _measured(
    mesh: trimesh.Trimesh, name: str, frame: AnatomicalFrame, region: Region | None
) -> Landmarks:
    """Return the landmarks of bone `name`: with a long axis, oriented distally, where
    `region` says it is a long bone."""
    if region is None or name not in region.long_bones:
        return measure(mesh, name, None)
    return measure(mesh, name, frame.distal, shaft=name in region.shaft_bones)
