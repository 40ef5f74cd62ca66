"""The patient's bones: the immutable `Anatomy` (bones, landmarks, frame, joints), how to
and how to load one from any importer (a region's bone names are its plugin's).

Units: mm. See `vsurgery.anatomy.model` for the data model and its operations.

The names below are imported on first use (`vsurgery.lazy.lazy_attributes`): the built-in
importers plugin lives in this package, and registering it must not import trimesh.
"""

from typing import TYPE_CHECKING

from vsurgery.lazy import lazy_attributes

if TYPE_CHECKING:
    from vsurgery.anatomy.frame import AnatomicalFrame
    from vsurgery.anatomy.joints import Joint, JointSurface
    from vsurgery.anatomy.landmarks import Landmarks
    from vsurgery.anatomy.load import load_anatomy
    from vsurgery.anatomy.model import Anatomy, Bone, JointSettings, Note

_EXPORTS = {
    "AnatomicalFrame": "vsurgery.anatomy.frame",
    "Joint": "vsurgery.anatomy.joints",
    "JointSurface": "vsurgery.anatomy.joints",
    "Landmarks": "vsurgery.anatomy.landmarks",
    "load_anatomy": "vsurgery.anatomy.load",
    "Anatomy": "vsurgery.anatomy.model",
    "Bone": "vsurgery.anatomy.model",
    "JointSettings": "vsurgery.anatomy.model",
    "Note": "vsurgery.anatomy.model",
}

__getattr__ = lazy_attributes(__name__, _EXPORTS)

__all__ = [
    "AnatomicalFrame",
    "Anatomy",
    "Bone",
    "Joint",
    "JointSettings",
    "JointSurface",
    "Landmarks",
    "Note",
    "load_anatomy",
]
