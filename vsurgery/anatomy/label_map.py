"""Read a label-map volume (NIfTI ``.nii``/``.nii.gz``, NRRD ``.nrrd``/``.nhdr``) into bones.

Each label named in the label table becomes one closed surface: the label's voxels,
lightly blurred (a Gaussian of half a voxel, so the iso-surface at 0.5 keeps the volume),
meshed by marching cubes in voxel coordinates and placed in world coordinates (mm) by the
image's affine (NIfTI: the sform/qform, RAS; NRRD: space origin and directions, turned to
RAS when the space is LPS), then smoothed without shrinking (Taubin) and decimated to a
target edge length. The label table maps label values to bone names: a dict, a JSON file
``{"1": "radius"}``, or a text table with one ``VALUE NAME`` per line (ITK-SNAP's label
description files read as well); without one, ``<image>.labels.json`` or
``<image>.labels.txt`` beside the image is used. The anatomy's region names the bones
(`vsurgery.anatomy.model.bone_name`: the wrist's reads ``Lunate_R`` as ``lunate``).
"""

from __future__ import annotations

import json
import re
import shlex
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import trimesh
from scipy import ndimage

from vsurgery.anatomy.checks import ImportSettings, checked_anatomy
from vsurgery.anatomy.frame import Side
from vsurgery.anatomy.model import Anatomy, JointSettings, Note, bone_name
from vsurgery.errors import AnatomyError, InputError
from vsurgery.geometry.fields import decimate, smooth
from vsurgery.plugins.types import Region
from vsurgery.schema import read_text

#: Default mean edge of the surfaces, mm.
TARGET_EDGE_MM = 0.8


def read_volume(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Return (labels (i, j, k) int, affine (4, 4) voxel index to world RAS mm)."""
    try:
        if str(path).lower().endswith((".nrrd", ".nhdr")):
            import nrrd

            data, header = nrrd.read(str(path))
            directions = np.asarray(header.get("space directions"), dtype=np.float64)
            origin = np.asarray(header.get("space origin", np.zeros(3)), dtype=np.float64)
            affine = np.eye(4)
            affine[:3, :3] = directions.T  # rows of space directions are the axes' steps
            affine[:3, 3] = origin
            space = str(header.get("space", "right-anterior-superior")).lower()
            if space in ("left-posterior-superior", "lps"):
                affine = np.diag([-1.0, -1.0, 1.0, 1.0]) @ affine
        else:
            import nibabel

            image = nibabel.load(str(path))
            data = np.asanyarray(image.dataobj)
            affine = np.asarray(image.affine, dtype=np.float64)
    except Exception as exc:  # nibabel and pynrrd raise many types for a bad file
        raise AnatomyError(f"{path}: cannot read it as a label map: {exc}") from exc
    if data.ndim != 3:
        raise AnatomyError(f"{path}: a label map has 3 dimensions, this has {data.ndim}")
    if not np.all(np.isfinite(affine)) or abs(np.linalg.det(affine[:3, :3])) < 1e-12:
        raise AnatomyError(f"{path}: the image's affine (voxel to world) is not usable")
    if not np.issubdtype(data.dtype, np.integer):
        rounded = np.rint(data)
        if not np.allclose(rounded, data):
            raise AnatomyError(f"{path}: the voxels are not integer labels")
        data = rounded
    return np.asarray(data).astype(np.int32), affine


def read_label_table(path: Path) -> dict[int, str]:
    """Return {label value: name} from a JSON or text label table."""
    text = read_text(path, "label table")
    if path.suffix == ".json":
        try:
            return {int(k): str(v) for k, v in json.loads(text).items()}
        except (ValueError, AttributeError) as exc:
            raise InputError(f"label table {path}: expected {{value: name}}: {exc}") from exc
    table = {}
    for number, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        words = shlex.split(line)
        if not re.fullmatch(r"-?\d+", words[0]) or len(words) < 2:
            raise InputError(f"label table {path}, line {number}: expected 'VALUE NAME'")
        # ITK-SNAP: IDX R G B A VIS MSH "LABEL"; the name is the quoted last field.
        table[int(words[0])] = words[-1] if len(words) > 2 else words[1]
    return table


def _label_table(image: Path, labels: Mapping[int, str] | str | Path | None) -> dict[int, str]:
    if isinstance(labels, Mapping):
        return {int(k): str(v) for k, v in labels.items()}
    if labels is not None:
        return read_label_table(Path(labels))
    stem = image.name.removesuffix(".gz").rsplit(".", 1)[0]
    for suffix in (".labels.json", ".labels.txt"):
        candidate = image.with_name(stem + suffix)
        if candidate.is_file():
            return read_label_table(candidate)
    raise InputError(
        f"{image}: give the label table (labels=... or --labels FILE), or put "
        f"{stem}.labels.json beside the image"
    )


def label_surface(
    mask: np.ndarray, offset: np.ndarray, affine: np.ndarray, target_edge: float
) -> trimesh.Trimesh:
    """Return the closed surface (world mm) of a boolean voxel `mask` whose voxel [0, 0, 0]
    is at index `offset` (3,) of the image with voxel-to-world `affine`."""
    from skimage.measure import marching_cubes

    padded = np.pad(mask.astype(np.float32), 2)
    blurred = ndimage.gaussian_filter(padded, sigma=0.5)
    vertices, faces, _, _ = marching_cubes(blurred, level=0.5)
    index = vertices + (np.asarray(offset) - 2)
    world = index @ affine[:3, :3].T + affine[:3, 3]
    mesh = trimesh.Trimesh(world, faces, process=False)
    if mesh.volume < 0:  # a mirroring affine turns the winding inside out
        mesh.invert()
    return decimate(smooth(mesh, 10), target_edge)


def load_label_map(
    source: str | Path,
    *,
    labels: Mapping[int, str] | str | Path | None = None,
    units: str = "mm",
    side: Side | None = None,
    target_edge: float = TARGET_EDGE_MM,
    require: Iterable[str] = (),
    checks: ImportSettings | None = None,
    joint_settings: JointSettings | None = None,
    region: Region | None = None,
) -> Anatomy:
    """Return the anatomy of the labelled bones in the image `source` (see the module)."""
    path = Path(source)
    table = _label_table(path, labels)
    data, affine = read_volume(path)
    log: list[Note] = []
    names: dict[int, str] = {}
    for value, label in sorted(table.items()):
        name = bone_name(label, region)
        if name is None:
            log.append(Note("warning", f"label {value} ({label!r}) names no bone; not read"))
            continue
        if name in names.values():
            first = next(v for v, n in names.items() if n == name)
            raise AnatomyError(f"{path}: labels {first} and {value} both name the {name}")
        names[value] = name
    present = set(np.unique(data).tolist()) - {0}
    for value in sorted(present - set(table)):
        log.append(
            Note("warning", f"label {value} is in the image but not in the table; not read")
        )
    boxes = ndimage.find_objects(np.where(np.isin(data, list(names)), data, 0))
    surfaces = {}
    for value, name in names.items():
        box = boxes[value - 1] if 0 < value <= len(boxes) else None
        if box is None:
            log.append(Note("warning", f"label {value} ({name}) has no voxels in the image", name))
            continue
        mask = data[box] == value
        offset = np.array([s.start for s in box])
        surfaces[name] = (
            label_surface(mask, offset, affine, target_edge),
            f"{path} label {value}",
        )
    if not surfaces:
        raise AnatomyError(f"{path}: none of the labels in the table has voxels in the image")
    spacing = np.linalg.norm(affine[:3, :3], axis=0)
    return checked_anatomy(
        surfaces,
        settings=checks or ImportSettings(units=units),  # type: ignore[arg-type]
        side=side,
        joint_settings=joint_settings,
        region=region,
        metadata={
            "source": str(path),
            "importer": "label-map",
            "labels": {str(v): n for v, n in names.items()},
            "voxel_spacing": spacing.tolist(),
            "target_edge_mm": target_edge,
        },
        log=log,
        require=require,
    )
