"""The wrist as a region of vsurgery: its bones, how they are spelt and ordered, its
joints' kinds, its anatomical frame, its cartilage and its colours (`WRIST`, the `Region`
this plugin registers and the shipped wrist is imported as).

Light on purpose: the plugin registers `WRIST` at start-up, so this module imports no
numpy (the frame's rules, in `vsurgery_wrist.frame`, are imported on first use).
"""

from __future__ import annotations

from vsurgery.lazy import lazy
from vsurgery.plugins.types import Region
from vsurgery_wrist.names import BONE_NAMES, FOREARM, LONG_BONES, canonical_name, joint_kind

#: Joints whose cartilage the reference study makes 0.8 mm thick; the others get 0.7 mm.
FOREARM_JOINTS = ("radiocarpal", "ulnocarpal")
#: Joint kinds that carry articular cartilage (intermetacarpal contacts do not).
CARTILAGE_JOINTS = ("radiocarpal", "ulnocarpal", "midcarpal", "intercarpal", "carpometacarpal")
#: A colour per bone: bone-ivory hues by group, so neighbours can be told apart.
BONE_COLOURS: dict[str, tuple[float, float, float]] = {
    "radius": (0.86, 0.80, 0.66),
    "ulna": (0.78, 0.74, 0.64),
    "scaphoid": (0.95, 0.70, 0.45),
    "lunate": (0.55, 0.75, 0.90),
    "triquetrum": (0.70, 0.85, 0.55),
    "pisiform": (0.85, 0.60, 0.80),
    "trapezium": (0.95, 0.85, 0.45),
    "trapezoid": (0.60, 0.85, 0.80),
    "capitate": (0.90, 0.55, 0.55),
    "hamate": (0.70, 0.65, 0.95),
    "mc1": (0.88, 0.86, 0.78),
    "mc2": (0.84, 0.82, 0.74),
    "mc3": (0.88, 0.86, 0.78),
    "mc4": (0.84, 0.82, 0.74),
    "mc5": (0.88, 0.86, 0.78),
}

#: The wrist, as the core reads it.
WRIST = Region(
    name="wrist",
    description="radius, ulna, the eight carpals and five metacarpals of a wrist",
    bones=BONE_NAMES,
    name_bone=canonical_name,
    long_bones=LONG_BONES,
    shaft_bones=FOREARM,
    frame=lazy("vsurgery_wrist.frame:derive_frame"),
    joint_kind=joint_kind,
    cartilage_joints=CARTILAGE_JOINTS,
    thick_cartilage_joints=FOREARM_JOINTS,
    # After a four-corner fusion the carpus extends at the radiolunate joint.
    extension_pivot=("radius", "lunate"),
    colours=BONE_COLOURS,
)
