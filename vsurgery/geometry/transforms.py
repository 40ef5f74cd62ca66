"""Rigid transforms and directions: rotations about an axis, frames from a normal, cones.

Transforms are (4, 4) homogeneous matrices acting on points in mm; directions are unit
(3,) vectors; angles are in degrees at the interface (radians only inside).
"""

from __future__ import annotations

import numpy as np

RigidTransform = np.ndarray  # (4, 4) float, homogeneous rigid transform, mm


def unit(vector: np.ndarray) -> np.ndarray:
    """Return `vector` (..., 3) scaled to unit length; a zero vector is a ValueError."""
    vector = np.asarray(vector, dtype=np.float64)
    norm = np.linalg.norm(vector, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError("a direction of zero length has no orientation")
    return vector / norm


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the angle between directions `a` and `b` (..., 3), degrees in [0, 180]."""
    cos = np.sum(unit(a) * unit(b), axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def rotation_matrix(axis: np.ndarray, angle_deg: float) -> np.ndarray:
    """Return the (3, 3) right-handed rotation by `angle_deg` about `axis` (Rodrigues)."""
    k = unit(axis)
    angle = np.radians(angle_deg)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * cross @ cross


def rigid(
    rotation: np.ndarray | None = None, translation: np.ndarray | None = None
) -> RigidTransform:
    """Return the (4, 4) transform x -> rotation @ x + translation."""
    transform = np.eye(4)
    if rotation is not None:
        transform[:3, :3] = rotation
    if translation is not None:
        transform[:3, 3] = translation
    return transform


def rotation_about(axis: np.ndarray, angle_deg: float, pivot: np.ndarray) -> RigidTransform:
    """Return the (4, 4) rotation by `angle_deg` about the line through `pivot` (mm) along
    `axis`."""
    rotation = rotation_matrix(axis, angle_deg)
    pivot = np.asarray(pivot, dtype=np.float64)
    return rigid(rotation, pivot - rotation @ pivot)


def apply(transform: RigidTransform, points: np.ndarray) -> np.ndarray:
    """Return `points` (n, 3) moved by `transform`."""
    points = np.asarray(points, dtype=np.float64)
    return points @ transform[:3, :3].T + transform[:3, 3]


def frame_from_normal(normal: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """Return a right-handed (3, 3) frame whose columns are (e1, e2, e3): e3 = `normal`, e1
    the part of `toward` perpendicular to it, e2 = e3 x e1.

    Raises ValueError when `toward` is parallel to `normal`.
    """
    e3 = unit(normal)
    e1 = np.asarray(toward, dtype=np.float64) - np.dot(toward, e3) * e3
    e1 = unit(e1)
    return np.column_stack([e1, np.cross(e3, e1), e3])


def tilted(
    axis: np.ndarray, tilt_deg: float, azimuth_deg: float, reference: np.ndarray
) -> np.ndarray:
    """Return `axis` tilted by `tilt_deg` toward the azimuth `azimuth_deg`, measured about
    `axis` from `reference` (any direction not parallel to `axis`)."""
    frame = frame_from_normal(axis, reference)
    t, a = np.radians(tilt_deg), np.radians(azimuth_deg)
    return unit(
        np.cos(t) * frame[:, 2] + np.sin(t) * (np.cos(a) * frame[:, 0] + np.sin(a) * frame[:, 1])
    )


def tilt_and_azimuth(
    axis: np.ndarray, direction: np.ndarray, reference: np.ndarray
) -> tuple[float, float]:
    """Return (tilt, azimuth) in degrees of `direction` relative to `axis`: the inverse of
    `tilted`."""
    frame = frame_from_normal(axis, reference)
    local = frame.T @ unit(direction)
    tilt = float(np.degrees(np.arccos(np.clip(local[2], -1.0, 1.0))))
    azimuth = float(np.degrees(np.arctan2(local[1], local[0]))) if tilt > 1e-9 else 0.0
    return tilt, azimuth


def cone_directions(
    axis: np.ndarray, half_angle_deg: float, rings: int, per_ring: int, reference: np.ndarray
) -> np.ndarray:
    """Return directions filling a cone about `axis`: the axis itself, then `rings` rings
    of `per_ring` directions at tilts up to `half_angle_deg`, (1 + rings * per_ring, 3)."""
    tilts = np.linspace(half_angle_deg / rings, half_angle_deg, rings) if rings else []
    frame = frame_from_normal(axis, reference)
    out = [frame[:, 2]]
    for i, tilt in enumerate(tilts):
        # Stagger successive rings by half a step so the directions cover the cone evenly.
        azimuths = np.radians((np.arange(per_ring) + 0.5 * (i % 2)) * 360.0 / per_ring)
        t = np.radians(tilt)
        ring = (
            np.cos(t) * frame[:, 2]
            + np.sin(t) * np.cos(azimuths)[:, None] * frame[:, 0]
            + np.sin(t) * np.sin(azimuths)[:, None] * frame[:, 1]
        )
        out.extend(ring)
    return unit(np.array(out))
