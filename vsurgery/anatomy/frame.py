"""Hold the anatomical frame of an anatomy: which way is distal, radial, dorsal.

The frame's axes are unit vectors in the coordinates of the bones (the scanner's or model's
frame; bones are never moved to fit it). For a right wrist ``distal × radial = dorsal``; a
left wrist is its mirror image, so there ``distal × radial = -dorsal``. Coordinates in the
frame (`AnatomicalFrame.to_local`: distal, radial, dorsal components) therefore read the
same on both sides, and a plugin that places an implant in them works on either hand.
How the frame is read from the bones is the region's (the wrist's: `vsurgery_wrist.frame`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from vsurgery.anatomy.frozen import read_only
from vsurgery.errors import AnatomyError

Side = Literal["right", "left"]


@dataclass(frozen=True, eq=False, kw_only=True)
class AnatomicalFrame:
    """The named axes of an anatomy: `distal`, `radial`, `dorsal` (3,) unit vectors, `origin`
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


def image_frame(origin: np.ndarray, side: Side = "right") -> AnatomicalFrame:
    """Return the frame assumed when the bones cannot give one: distal +z, radial +x and
    dorsal +y of the input's coordinates (mirrored for a left wrist)."""
    radial = np.array([1.0, 0.0, 0.0]) if side == "right" else np.array([-1.0, 0.0, 0.0])
    return AnatomicalFrame(
        origin=origin, distal=[0.0, 0.0, 1.0], radial=radial, dorsal=[0.0, 1.0, 0.0], side=side
    )
