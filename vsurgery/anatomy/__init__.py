"""The patient's bones: the immutable `Anatomy` (bones, landmarks, frame, joints), how to
load one from any importer, and the bone names.

Units: mm. See `vsurgery.anatomy.model` for the data model and its operations.

The names below are imported on first use (`vsurgery.lazy.lazy_attributes`): the built-in
importers plugin lives in this package, and registering it must not import trimesh.
"""

from typing import TYPE_CHECKING

from vsurgery.lazy import lazy_attributes

if TYPE_CHECKING:
    from vsurgery.anatomy.frame import AnatomicalFrame, derive_frame
    from vsurgery.anatomy.joints import Joint, JointSurface
    from vsurgery.anatomy.landmarks import Landmarks
    from vsurgery.anatomy.load import load_anatomy
    from vsurgery.anatomy.model import Anatomy, Bone, JointSettings, Note
    from vsurgery.anatomy.names import BONE_NAMES, canonical_name

_EXPORTS = {
    "AnatomicalFrame": "vsurgery.anatomy.frame",
    "derive_frame": "vsurgery.anatomy.frame",
    "Joint": "vsurgery.anatomy.joints",
    "JointSurface": "vsurgery.anatomy.joints",
    "Landmarks": "vsurgery.anatomy.landmarks",
    "load_anatomy": "vsurgery.anatomy.load",
    "Anatomy": "vsurgery.anatomy.model",
    "Bone": "vsurgery.anatomy.model",
    "JointSettings": "vsurgery.anatomy.model",
    "Note": "vsurgery.anatomy.model",
    "BONE_NAMES": "vsurgery.anatomy.names",
    "canonical_name": "vsurgery.anatomy.names",
}

__getattr__ = lazy_attributes(__name__, _EXPORTS)

__all__ = [
    "BONE_NAMES",
    "AnatomicalFrame",
    "Anatomy",
    "Bone",
    "Joint",
    "JointSettings",
    "JointSurface",
    "Landmarks",
    "Note",
    "canonical_name",
    "derive_frame",
    "load_anatomy",
]
