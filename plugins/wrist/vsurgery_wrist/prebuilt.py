"""Ship the shipped wrist's slow, deterministic parts prebuilt: the default distal radius
and ulna, and the joints of the whole wrist.

Synthesising the forearm (about 10 s on 2 cores) and finding the wrist's 27 joints (about
9 s) made the first load of the shipped wrist on a fresh machine take 20 to 40 s, against
the 5 s it should take. Both depend only on the myo-sim carpus, the `ForearmShape` and the
`JointSettings`; so the default case is computed once, by running this module, and stored
as package data (``data/prebuilt-wrist.npz``, about 1 MB) under a key of exactly those
inputs (a hash of the checked carpal surfaces, the shape and the settings). At load the key
is computed from the inputs at hand: when it matches, the stored result is used; any other
shape, settings or carpus is computed (and cached) as before. The tests compute the default
case afresh and compare it with the stored one, so a change to the synthesis or to how
joints are found that is not followed by a rebuild fails there::

    .venv/bin/python -m vsurgery_wrist.prebuilt      # rewrite data/prebuilt-wrist.npz
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import trimesh

from vsurgery.anatomy.frame import AnatomicalFrame
from vsurgery.anatomy.joints import find_joints, joints_to_arrays
from vsurgery.anatomy.model import JointSettings
from vsurgery.cache import content_key
from vsurgery.io import atomic_write_bytes
from vsurgery_wrist import forearm
from vsurgery_wrist.forearm import ForearmShape
from vsurgery_wrist.region import WRIST

DATA = Path(__file__).parent / "data" / "prebuilt-wrist.npz"
#: The stored arrays' layout; a change of layout changes every key.
FORMAT = 1


def inputs_key(
    surfaces: Mapping[str, trimesh.Trimesh], shape: ForearmShape, settings: JointSettings
) -> str:
    """Return the hash of everything the prebuilt data depends on."""
    meshes = [a for n in sorted(surfaces) for a in (surfaces[n].vertices, surfaces[n].faces)]
    return content_key([f"prebuilt-wrist {FORMAT}", repr(shape), repr(settings), *meshes])


def load(
    surfaces: Mapping[str, trimesh.Trimesh], shape: ForearmShape, settings: JointSettings
) -> dict[str, np.ndarray] | None:
    """Return the prebuilt forearm and joints (`forearm.forearm_to_arrays` and
    `joints_to_arrays` arrays) if they were built from these carpal `surfaces` (mm),
    `shape` and `settings`; else None."""
    if not DATA.is_file():
        return None
    with np.load(DATA) as stored:
        if str(stored["key"]) != inputs_key(surfaces, shape, settings):
            return None
        return {k: stored[k] for k in stored.files if k != "key"}


def build(
    surfaces: Mapping[str, trimesh.Trimesh],
    frame: AnatomicalFrame,
    shape: ForearmShape,
    settings: JointSettings,
) -> dict[str, np.ndarray]:
    """Return the forearm synthesised under the carpal `surfaces` (mm) and the joints of
    the whole wrist, as the arrays `load` returns, with their ``key``."""
    built, points = forearm.synthesise_forearm(surfaces, frame, shape)
    joints = find_joints(
        {**built, **surfaces},
        None,
        settings.max_gap,
        settings.max_angle,
        settings.min_area,
        WRIST,
    )
    return {
        "key": np.array(inputs_key(surfaces, shape, settings)),
        **forearm.forearm_to_arrays(built, points),
        **joints_to_arrays(joints),
    }


def main() -> None:
    """Rebuild ``data/prebuilt-wrist.npz`` for the default shape and joint settings."""
    from vsurgery_wrist.shipped import read_carpus  # shipped imports this module

    surfaces, frame, _ = read_carpus()
    arrays = build(surfaces, frame, ForearmShape(), JointSettings())
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    DATA.parent.mkdir(exist_ok=True)
    atomic_write_bytes(DATA, buffer.getvalue())
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e6:.1f} MB, key {arrays['key']})")


if __name__ == "__main__":
    main()
