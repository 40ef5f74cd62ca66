"""Derive the anatomical frame of a wrist from its bones: which way is distal, radial, dorsal.

The frame's axes are unit vectors in the coordinates of the bones (the scanner's or model's
frame; bones are never moved to fit it). For a right wrist ``distal × radial = dorsal``; a
left wrist is its mirror image, so there ``distal × radial = -dorsal``. Coordinates in the
frame (`AnatomicalFrame.to_local`: distal, radial, dorsal components) therefore read the
same on both sides, and a plugin that places an implant in them works on either hand.

Derivation (`derive_frame`):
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
from dataclasses import dataclass
from typing import Literal

import numpy as np

from vsurgery.anatomy.frozen import read_only
from vsurgery.errors import AnatomyError

Side = Literal["right", "left"]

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


@dataclass(frozen=True, eq=False, kw_only=True)
class AnatomicalFrame:
    """The named axes of a wrist: `distal`, `radial`, `dorsal` (3,) unit vectors, `origin`
    (3,) float, mm, and `side` ("right" or "left")."""

    origin: np.ndarray
    distal: np.ndarray
    radial: np.ndarray
    dorsal: np.ndarray
    side: Side

    def __post_init__(self) -> None:
        for name in ("origin", "distal", "radial", "dorsal"):
            object.__setattr__(self, name, read_only(getattr(self, name)))
        basis = self.basis
        if not np.allclose(basis @ basis.T, np.eye(3), atol=1e-6):
            raise AnatomyError("anatomical frame: distal, radial, dorsal must be orthonormal")
        handed = np.linalg.det(basis)
        if (handed > 0) != (self.side == "right"):
            raise AnatomyError(
                f"anatomical frame: distal × radial is {'' if handed > 0 else '-'}dorsal, "
                f"which is a {'right' if handed > 0 else 'left'} wrist, but side is {self.side!r}"
            )

    @property
    def basis(self) -> np.ndarray:
        """(3, 3) float: rows distal, radial, dorsal (det +1 right wrist, -1 left)."""
        return np.stack([self.distal, self.radial, self.dorsal])

    @property
    def proximal(self) -> np.ndarray:
        return -self.distal

    @property
    def ulnar(self) -> np.ndarray:
        return -self.radial

    @property
    def palmar(self) -> np.ndarray:
        return -self.dorsal

    def axis(self, name: str) -> np.ndarray:
        """Return the unit vector called `name` (distal, proximal, radial, ulnar, dorsal,
        palmar)."""
        names = ("distal", "proximal", "radial", "ulnar", "dorsal", "palmar")
        if name not in names:
            raise AnatomyError(f"unknown anatomical direction {name!r}; expected one of {names}")
        return np.asarray(getattr(self, name))

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """Return `points` (n, 3) mm as (distal, radial, dorsal) coordinates from the origin."""
        return (np.asarray(points, dtype=np.float64) - self.origin) @ self.basis.T

    def to_global(self, local: np.ndarray) -> np.ndarray:
        """Return (distal, radial, dorsal) coordinates (n, 3) mm as points of the bones' frame."""
        return np.asarray(local, dtype=np.float64) @ self.basis + self.origin

    def transformed(self, transform: np.ndarray) -> AnatomicalFrame:
        """Return the frame moved by a rigid `transform` (4, 4) (proper rotation)."""
        rotation, shift = np.asarray(transform)[:3, :3], np.asarray(transform)[:3, 3]
        return AnatomicalFrame(
            origin=rotation @ self.origin + shift,
            distal=rotation @ self.distal,
            radial=rotation @ self.radial,
            dorsal=rotation @ self.dorsal,
            side=self.side,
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


def image_frame(origin: np.ndarray, side: Side = "right") -> AnatomicalFrame:
    """Return the frame assumed when the bones cannot give one: distal +z, radial +x and
    dorsal +y of the input's coordinates (mirrored for a left wrist)."""
    radial = np.array([1.0, 0.0, 0.0]) if side == "right" else np.array([-1.0, 0.0, 0.0])
    return AnatomicalFrame(
        origin=origin, distal=[0.0, 0.0, 1.0], radial=radial, dorsal=[0.0, 1.0, 0.0], side=side
    )
