"""Rays cast against closed surfaces: where each ray enters and leaves each surface.

A ray starts at a point (mm) and runs along a unit direction. `bone_paths` casts many rays
at once against each bone's closed surface and returns, per ray, the stretches inside each
bone (`Crossing`), exact to the surface mesh, with no sampling; `first_crossings` gives
only the first stretch of each, as arrays.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import trimesh


@dataclass(frozen=True)
class Crossing:
    """A stretch of a trajectory inside one bone: from `enter` to `exit`, mm from the start."""

    bone: str
    enter: float
    exit: float

    @property
    def length(self) -> float:
        """The length of the stretch, mm."""
        return self.exit - self.enter


def bone_paths(
    bones: Mapping[str, trimesh.Trimesh], starts: np.ndarray, axes: np.ndarray
) -> list[list[Crossing]]:
    """Return, for each trajectory (`starts` (k, 3) mm, unit `axes` (k, 3)), its crossings
    of every bone sorted by entry: where it enters and leaves each closed surface.

    A trajectory that starts inside a bone enters it at 0.
    """
    starts = np.atleast_2d(np.asarray(starts, dtype=np.float64))
    axes = np.atleast_2d(np.asarray(axes, dtype=np.float64))
    paths: list[list[Crossing]] = [[] for _ in range(len(starts))]
    for name, mesh in bones.items():
        rays, t, leaving = _hits(mesh, starts, axes)
        if not len(rays):
            continue
        # The hits are sorted by ray: split them into each ray's run at once.
        starts_at = np.flatnonzero(np.r_[True, rays[1:] != rays[:-1]])
        for first, last in zip(starts_at, np.r_[starts_at[1:], len(rays)], strict=True):
            paths[rays[first]].extend(_stretches(name, t[first:last], leaving[first:last]))
    return [sorted(p, key=lambda c: c.enter) for p in paths]


def first_crossings(
    bones: Mapping[str, trimesh.Trimesh], starts: np.ndarray, axes: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return, for each trajectory (`starts` (k, 3) mm, unit `axes` (k, 3)), its first
    crossing of any bone as arrays: the bone's index in `bones` (-1: none), where it enters
    (0 if it starts inside) and where it leaves, mm; the first stretch of `bone_paths`,
    without a Python object per ray (a placement scores tens of thousands)."""
    starts = np.atleast_2d(np.asarray(starts, dtype=np.float64))
    axes = np.atleast_2d(np.asarray(axes, dtype=np.float64))
    bone = np.full(len(starts), -1)
    enter, leave = np.full(len(starts), np.inf), np.full(len(starts), np.inf)
    for index, mesh in enumerate(bones.values()):
        rays, t, leaving = _hits(mesh, starts, axes)
        if not len(rays):
            continue
        first = np.flatnonzero(np.r_[True, rays[1:] != rays[:-1]])
        # The first event an exit: the ray began inside, from 0 to there. Else it enters
        # there and leaves at the next event, when that is the same ray's and an exit.
        inside = leaving[first]
        following = np.minimum(first + 1, len(rays) - 1)
        closed = (following > first) & (rays[following] == rays[first]) & leaving[following]
        start = np.where(inside, 0.0, t[first])
        stop = np.where(inside, t[first], np.where(closed, t[following], np.nan))
        which = rays[first]
        nearer = ~np.isnan(stop) & (start < enter[which])
        which, start, stop = which[nearer], start[nearer], stop[nearer]
        bone[which], enter[which], leave[which] = index, start, stop
    return bone, enter, leave


def _hits(
    mesh: trimesh.Trimesh, starts: np.ndarray, axes: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return where the rays meet the closed surface `mesh`, sorted by ray then distance:
    (ray index, distance mm, whether it leaves there), one hit per event."""
    locations, rays, faces = mesh.ray.intersects_location(starts, axes, multiple_hits=True)
    if len(rays) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=bool)
    t = np.einsum("ij,ij->i", locations - starts[rays], axes[rays])
    leaving = np.einsum("ij,ij->i", mesh.face_normals[faces], axes[rays]) > 0
    order = np.lexsort((t, rays))
    rays, t, leaving = rays[order], t[order], leaving[order]
    # A ray through an edge or vertex reports each face there: keep one hit per event.
    distinct = np.ones(len(t), dtype=bool)
    distinct[1:] = ~(
        (rays[1:] == rays[:-1]) & (np.abs(t[1:] - t[:-1]) < 1e-6) & (leaving[1:] == leaving[:-1])
    )
    return rays[distinct], t[distinct], leaving[distinct]


def _stretches(bone: str, t: np.ndarray, leaving: np.ndarray) -> list[Crossing]:
    """Pair the entries and exits of one ray with one closed surface, in order along it."""
    out = []
    enter = 0.0 if len(leaving) and leaving[0] else None  # first event an exit: began inside
    for ti, out_going in zip(t, leaving, strict=True):
        if not out_going and enter is None:
            enter = float(ti)
        elif out_going and enter is not None:
            out.append(Crossing(bone, enter, float(ti)))
            enter = None
    return out
