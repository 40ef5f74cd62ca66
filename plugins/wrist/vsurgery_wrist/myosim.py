"""Read the wrist bones of MyoSuite's `myo-sim` model and place them in one frame, in mm.

`myo-sim` (PyPI, Apache-2.0) carries the MoBL-ARMS upper-limb bone surfaces as STL files in
metres, each in its own body frame, and MuJoCo XML that places every body relative to its
parent. At the model's reference pose (every joint angle 0) a body's placement is its
``pos`` (and ``quat``, if any) composed down the body tree. This module reads those with
the standard library's XML parser; MuJoCo itself is not needed.

The common frame is the MoBL ``radius_r`` body frame of the right arm: +x radial, +y
proximal, +z dorsal, origin at the proximal radius.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import metadata, resources
from pathlib import Path

import numpy as np
import trimesh

from vsurgery.errors import AnatomyError
from vsurgery_wrist.names import canonical_name

#: The model files, inside the package's ``models`` folder.
CHAIN_XML = "arm/assets/myoarm_r_chain.xml"
ASSETS_XML = "arm/assets/myoarm_r_assets.xml"
#: The body whose frame is the common frame.
FRAME_BODY = "radius_r"
METRES_TO_MM = 1000.0

#: Axes of the common frame as anatomical directions (right arm, reference pose).
DISTAL = np.array([0.0, -1.0, 0.0])
RADIAL = np.array([1.0, 0.0, 0.0])
DORSAL = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PlacedSurface:
    """One bone of the model: its canonical name, the STL it comes from, the rigid
    placement (4, 4) from its body frame (mm) to the common frame, and the surface in mm in
    the common frame (as stored: not repaired)."""

    name: str
    source: Path
    placement: np.ndarray
    mesh: trimesh.Trimesh


def models_folder() -> Path:
    """Return the installed `myo-sim` package's ``models`` folder."""
    try:
        folder = Path(str(resources.files("myo_sim") / "models"))
    except ModuleNotFoundError as exc:
        raise AnatomyError(
            "the shipped wrist needs the myo-sim package: pip install myo-sim "
            "(a dependency of vsurgery-wrist)"
        ) from exc
    if not (folder / CHAIN_XML).is_file():
        raise AnatomyError(f"myo-sim at {folder} has no {CHAIN_XML}; reinstall myo-sim")
    return folder


def version() -> str:
    """Return the installed `myo-sim` version."""
    return metadata.version("myo-sim")


def _placement(element: ET.Element, where: str) -> np.ndarray:
    """Return the rigid transform (4, 4), metres, of a body or geom's pos and quat."""
    for attribute in ("euler", "axisangle", "xyaxes", "zaxis"):
        if attribute in element.attrib:
            raise AnatomyError(f"myo-sim {where}: orientation by {attribute!r} is not supported")
    transform = np.eye(4)
    transform[:3, 3] = [float(x) for x in element.get("pos", "0 0 0").split()]
    if "quat" in element.attrib:
        w, x, y, z = (float(v) for v in element.get("quat", "").split())
        transform[:3, :3] = trimesh.transformations.quaternion_matrix([w, x, y, z])[:3, :3]
    return transform


def _mesh_files(folder: Path) -> dict[str, Path]:
    assets = ET.parse(folder / ASSETS_XML).getroot()
    return {m.get("name", ""): folder / m.get("file", "") for m in assets.iter("mesh")}


def read_wrist(folder: Path | None = None) -> dict[str, PlacedSurface]:
    """Return every carpal and metacarpal of the model, placed in the common frame (mm).

    Bones are found as the mesh geoms of the bodies below ``radius_r`` whose STL file name
    names a carpal or metacarpal (``lunate.stl``, ``3mc.stl``).
    """
    folder = folder or models_folder()
    files = _mesh_files(folder)
    chain = ET.parse(folder / CHAIN_XML).getroot()
    frame_body = next((b for b in chain.iter("body") if b.get("name") == FRAME_BODY), None)
    if frame_body is None:
        raise AnatomyError(f"myo-sim {CHAIN_XML} has no body {FRAME_BODY!r}")

    placed: dict[str, PlacedSurface] = {}

    def visit(body: ET.Element, to_frame: np.ndarray) -> None:
        for geom in body.findall("geom"):
            path = files.get(geom.get("mesh", ""))
            name = canonical_name(path.stem) if path is not None else None
            if name is None or name in ("radius", "ulna"):
                continue
            where = f"geom {geom.get('name')!r}"
            to_common = to_frame @ _placement(geom, where)
            to_common[:3, 3] *= METRES_TO_MM
            mesh = trimesh.load_mesh(path, process=True)  # STL: merge the per-face vertices
            mesh.apply_scale(METRES_TO_MM)
            mesh.apply_transform(to_common)
            placed[name] = PlacedSurface(name, path, to_common, mesh)
        for child in body.findall("body"):
            visit(child, to_frame @ _placement(child, f"body {child.get('name')!r}"))

    for child in frame_body.findall("body"):
        visit(child, _placement(child, f"body {child.get('name')!r}"))
    return placed
