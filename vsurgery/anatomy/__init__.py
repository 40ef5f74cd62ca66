"""The patient's bones: the immutable `Anatomy` (bones, landmarks, frame, joints), how to
load one from any importer, and the bone names.

Units: mm. See `vsurgery.anatomy.model` for the data model and its operations.
"""

from vsurgery.anatomy.frame import AnatomicalFrame, derive_frame
from vsurgery.anatomy.joints import Joint, JointSurface
from vsurgery.anatomy.landmarks import Landmarks
from vsurgery.anatomy.load import load_anatomy
from vsurgery.anatomy.model import Anatomy, Bone, JointSettings, Note
from vsurgery.anatomy.names import BONE_NAMES, canonical_name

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
