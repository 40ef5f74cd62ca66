"""Derive the anatomical frame of a wrist from its bones: which way is distal, radial, dorsal.

The frame's axes are unit vectors in the coordinates of the bones (`derive_frame`):
- distal: the long axis of the radius when present (the forearm's axis), else the primary
  axis of the third metacarpal, else the line from the lunate to the capitate, pointing
  from the carpus to the fingers;
- radial: from the ulnar to the radial bone of each pair present (ulna to radius, hamate to
  trapezium, mc5 to mc2, triquetrum to scaphoid), made orthogonal to distal;
- dorsal: perpendicular to both, on the side of the capitate and the central metacarpals
  as against the palmar bones (thumb metacarpal, pisiform, trapezium);
- origin: the centre of volume of the capitate, near the wrist's centre of rotation.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from vsurgery.anatomy.frame import AnatomicalFrame, Side
from vsurgery.errors import AnatomyError

#: (radial bone, ulnar bone) pairs whose difference points radially.
RADIAL_PAIRS = (
    ("radius", "ulna"),
    ("trapezium", "hamate"),
    ("mc2", "mc5"),
    ("scaphoid", "triquetrum"),
)
#: Bones dorsal of the palmar group below, on average.
DORSAL_BONES = ("capitate", "mc2", "mc3", "mc4")
PALMAR_BONES = ("mc1", "pisiform", "trapezium")


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    """Return `v` scaled to unit length, or raise `AnatomyError` saying `what` has none."""
    v = np.asarray(v, dtype=np.float64)
    length = float(np.linalg.norm(v))
    if not length > 1e-9:  # zero, or NaN
        raise AnatomyError(f"anatomical frame: {what}, so it gives no direction")
    return v / length


def _between(centroids: Mapping[str, np.ndarray], start: str, end: str) -> np.ndarray:
    """Return the unit direction from bone `start`'s centroid to bone `end`'s."""
    return _unit(
        centroids[end] - centroids[start],
        f"the {start}'s and the {end}'s centres of volume coincide (are they one bone, in "
        "two files?)",
    )


def derive_frame(
    centroids: Mapping[str, np.ndarray],
    long_axes: Mapping[str, np.ndarray],
    side: Side | None = None,
) -> AnatomicalFrame:
    """Return the anatomical frame of a wrist from its bones' centroids and long axes.

    `centroids` (3,) mm by bone name; `long_axes` (3,) unit vectors by bone name with any
    sign (the radius's or mc3's is used). `side` overrides the side read from the bones
    (the positions of palmar and dorsal bones); a contradiction is an `AnatomyError`.
    """
    where = "anatomical frame"
    axis_bone = next((b for b in ("radius", "mc3") if b in long_axes), None)
    if "capitate" not in centroids or (axis_bone is None and "lunate" not in centroids):
        raise AnatomyError(
            f"{where}: needs the capitate and the radius, the third metacarpal (mc3) or the "
            f"lunate to find the distal direction; the bones are {sorted(centroids)}"
        )
    if axis_bone is None:  # from the proximal to the distal row
        distal = _between(centroids, "lunate", "capitate")
    else:
        distal = _unit(long_axes[axis_bone], f"the {axis_bone}'s long axis is zero")
        # Distal points from the carpus (capitate) to the fingers; a radius lies proximal.
        toward = centroids["capitate"] - centroids[axis_bone]
        if axis_bone == "mc3":
            toward = -toward
        if distal @ toward < 0:
            distal = -distal

    radial = np.zeros(3)
    for radial_bone, ulnar_bone in RADIAL_PAIRS:
        if radial_bone in centroids and ulnar_bone in centroids:
            radial += _between(centroids, ulnar_bone, radial_bone)
    radial -= (radial @ distal) * distal
    if np.linalg.norm(radial) < 1e-6:
        raise AnatomyError(
            f"{where}: needs a radial and an ulnar bone (radius and ulna, trapezium and "
            f"hamate, mc2 and mc5, or scaphoid and triquetrum) to find the radial direction"
        )
    radial = radial / np.linalg.norm(radial)
    normal = np.cross(distal, radial)

    dorsal_set = [centroids[b] for b in DORSAL_BONES if b in centroids]
    palmar_set = [centroids[b] for b in PALMAR_BONES if b in centroids]
    read_side: Side | None = None
    if dorsal_set and palmar_set:
        cue = np.mean(dorsal_set, axis=0) - np.mean(palmar_set, axis=0)
        read_side = "right" if cue @ normal > 0 else "left"
    if side is None:
        if read_side is None:
            raise AnatomyError(
                f"{where}: cannot tell dorsal from palmar without the thumb metacarpal, "
                f"pisiform or trapezium; give the side (right or left)"
            )
        side = read_side
    elif read_side is not None and read_side != side:
        raise AnatomyError(
            f"{where}: the bones are those of a {read_side} wrist, but side {side!r} was given; "
            f"mirror the anatomy or give the right side"
        )
    dorsal = normal if side == "right" else -normal
    return AnatomicalFrame(
        origin=centroids["capitate"], distal=distal, radial=radial, dorsal=dorsal, side=side
    )
