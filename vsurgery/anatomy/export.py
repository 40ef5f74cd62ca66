"""Write an anatomy out: one STL per bone and ``anatomy.json`` (frame, landmarks, joints,
metadata and import log), into an `OutputFolder` so a failed export leaves nothing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vsurgery import __version__
from vsurgery.anatomy.model import Anatomy
from vsurgery.io import OutputFolder, write_json


def anatomy_record(anatomy: Anatomy) -> dict[str, Any]:
    """Return everything about `anatomy` but its surfaces, JSON-ready (mm, mm^2, mm^3)."""
    frame = anatomy.frame
    return {
        "vsurgery": __version__,
        "units": "mm",
        "metadata": dict(anatomy.metadata),
        "frame": {
            "side": frame.side,
            "origin": frame.origin,
            "distal": frame.distal,
            "radial": frame.radial,
            "dorsal": frame.dorsal,
        },
        "bones": {
            bone.name: {
                "file": f"{bone.name}.stl",
                "triangles": len(bone.faces),
                "volume_mm3": bone.volume,
                "area_mm2": float(bone.mesh.area),
                "centroid": bone.landmarks.centroid,
                "inertia_axes": bone.landmarks.inertia_axes,
                "long_axis": bone.landmarks.long_axis,
                "points": dict(bone.landmarks.points),
            }
            for bone in anatomy
        },
        "joint_settings": {
            "max_gap_mm": anatomy.joint_settings.max_gap,
            "max_angle_deg": anatomy.joint_settings.max_angle,
            "min_area_mm2": anatomy.joint_settings.min_area,
        },
        "joints": [
            {
                "name": joint.name,
                "kind": joint.kind,
                "bones": list(joint.bones),
                "min_gap_mm": joint.min_gap,
                "mean_gap_mm": joint.mean_gap,
                "surfaces": {
                    s.bone: {"area_mm2": s.area, "faces": s.faces, "gap_mm": np.round(s.gap, 4)}
                    for s in joint.surfaces
                },
            }
            for joint in anatomy.joints
        ],
        "log": [{"kind": n.kind, "bone": n.bone, "message": n.message} for n in anatomy.log],
    }


def write_anatomy(anatomy: Anatomy, out: OutputFolder) -> list[Path]:
    """Write `anatomy` into `out` (one binary STL per bone, ``anatomy.json``); return the
    written files (relative)."""
    for bone in anatomy:
        bone.mesh.export(out.path(f"{bone.name}.stl"))
    write_json(out.path("anatomy.json"), anatomy_record(anatomy))
    return [Path(f"{b.name}.stl") for b in anatomy] + [Path("anatomy.json")]
