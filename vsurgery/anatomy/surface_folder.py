"""Read a folder of surface files, one bone per file (STL, PLY, OBJ, OFF).

Bones are named from the file names with the synonyms of `vsurgery.anatomy.names`
(``Lunate_R.stl``, ``os_capitatum.ply``, ``MC3.obj``, ``third_metacarpal.off``), or from a
mapping file: ``mapping.json`` / ``mapping.toml`` in the folder, or one given, mapping file
names to bone names (``{"seg_07.stl": "lunate"}``; a bone name of ``""`` or ``"ignore"``
skips the file). A surface file that names no bone is reported in the log, never silently
dropped; two files for one bone are an error. A folder written by ``vsurgery anatomy
import`` holds ``anatomy.json``: its file names, frame, landmark points and metadata (the
provenance) are read back with the surfaces.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import trimesh

from vsurgery.anatomy.checks import ImportSettings, checked_anatomy
from vsurgery.anatomy.frame import AnatomicalFrame, Side
from vsurgery.anatomy.importers import SURFACE_SUFFIXES
from vsurgery.anatomy.model import Anatomy, JointSettings, Note
from vsurgery.anatomy.names import BONE_NAMES, canonical_name
from vsurgery.errors import AnatomyError, InputError

MAPPING_FILES = ("mapping.json", "mapping.toml")
SKIP = ("", "ignore", "skip")


def surface_files(folder: Path) -> list[Path]:
    """Return the surface files directly in `folder`, sorted by name."""
    return sorted(
        p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in SURFACE_SUFFIXES
    )


def read_mapping(path: Path) -> dict[str, str]:
    """Return a mapping file's {file name: bone name}, checking the bone names."""
    try:
        text = path.read_text(encoding="utf-8")
        raw = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (OSError, ValueError) as exc:
        raise InputError(f"mapping file {path}: cannot read it: {exc}") from exc
    if not isinstance(raw, dict) or not all(isinstance(v, str) for v in raw.values()):
        raise InputError(f"mapping file {path}: expected file names mapped to bone names")
    mapping = {}
    for file_name, bone in raw.items():
        name = bone if bone in SKIP else canonical_name(bone)
        if name is None:
            raise InputError(
                f"mapping file {path}: {bone!r} (for {file_name}) is not a bone; bones are "
                f"{', '.join(BONE_NAMES)}"
            )
        mapping[file_name] = name
    return mapping


def read_surface(path: Path) -> trimesh.Trimesh | None:
    """Return the surface in `path`, or raise `AnatomyError` if it cannot be read."""
    if path.stat().st_size == 0:
        raise AnatomyError(f"{path}: the file is empty")
    if path.suffix.lower() == ".stl":
        _check_binary_stl_size(path)
    try:
        loaded = trimesh.load_mesh(path, process=False)
    except Exception as exc:  # trimesh raises many types for a bad file
        raise AnatomyError(f"{path}: cannot read it as {path.suffix[1:].upper()}: {exc}") from exc
    if isinstance(loaded, trimesh.Scene):
        loaded = loaded.to_mesh() if loaded.geometry else None
    if not isinstance(loaded, trimesh.Trimesh):
        return None
    return loaded


def _check_binary_stl_size(path: Path) -> None:
    """Raise `AnatomyError` if `path` is a binary STL whose size is not what its header's
    triangle count makes it (84 bytes and 50 a triangle): a truncated or padded file, which
    a reader would otherwise take for a text STL and fail on in another way."""
    size = path.stat().st_size
    with path.open("rb") as stream:
        head = stream.read(84)
    if head[:5].lower() == b"solid" and _looks_like_text(path):
        return
    if len(head) < 84:
        raise AnatomyError(
            f"{path}: a binary STL of {size} bytes, shorter than its 84-byte header"
        )
    triangles = int.from_bytes(head[80:84], "little")
    expected = 84 + 50 * triangles
    if size != expected:
        whole = (size - 84) // 50
        raise AnatomyError(
            f"{path}: a binary STL whose header declares {triangles} triangles "
            f"({expected} bytes), but the file holds {size} bytes ({whole} whole "
            f"triangles): it is {'truncated' if size < expected else 'padded or corrupt'}"
        )


def _looks_like_text(path: Path) -> bool:
    """Whether an STL that starts with 'solid' is text (binary files may start so too)."""
    with path.open("rb") as stream:
        sample = stream.read(4096)
    return b"\0" not in sample and (b"facet" in sample or len(sample) < 4096)


def load_folder(
    source: str | Path,
    *,
    mapping: str | Path | Mapping[str, str] | None = None,
    units: str = "mm",
    side: Side | None = None,
    require: Iterable[str] = (),
    checks: ImportSettings | None = None,
    joint_settings: JointSettings | None = None,
) -> Anatomy:
    """Return the anatomy of the surface files in folder `source` (see the module)."""
    folder = Path(source)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a folder")
    if isinstance(mapping, Mapping):
        given = {k: (v if v in SKIP else canonical_name(v) or v) for k, v in mapping.items()}
    else:
        path = (
            Path(mapping)
            if mapping
            else next((folder / m for m in MAPPING_FILES if (folder / m).is_file()), None)
        )
        given = read_mapping(path) if path else {}
    record = _exported_record(folder) if mapping is None else None
    if record is not None:
        given = {bone["file"]: name for name, bone in record["bones"].items()}
    log: list[Note] = []
    chosen: dict[str, Path] = {}
    duplicates: dict[str, list[str]] = {}
    for path in surface_files(folder):
        name = given[path.name] if path.name in given else canonical_name(path.stem)
        if name in SKIP:
            log.append(Note("info", f"skipped {path.name} as the mapping says"))
            continue
        if name is None:
            log.append(
                Note(
                    "warning",
                    f"{path.name} names no bone and was not read; map it in "
                    "mapping.json to use it",
                )
            )
            continue
        if name in chosen:
            duplicates.setdefault(name, [chosen[name].name]).append(path.name)
        chosen[name] = path
    if duplicates:
        listed = "; ".join(f"{n}: {', '.join(files)}" for n, files in duplicates.items())
        raise AnatomyError(
            f"{folder}: more than one file for a bone ({listed}); keep one or map the others "
            "to 'ignore' in mapping.json"
        )
    if not chosen:
        raise AnatomyError(f"{folder}: no file names a bone; add a mapping.json")
    settings = checks or ImportSettings(units=units)  # type: ignore[arg-type]
    metadata = {
        **(record["metadata"] if record else {}),
        "source": str(folder),
        "importer": "surface-folder",
        "files": {n: p.name for n, p in chosen.items()},
    }
    return checked_anatomy(
        {name: (read_surface(path), str(path)) for name, path in chosen.items()},
        settings=settings,
        side=side,
        frame=_exported_frame(record) if record and side is None else None,
        points=_exported_points(record) if record else None,
        joint_settings=joint_settings,
        metadata=metadata,
        log=log,
        require=require,
    )


def _exported_record(folder: Path) -> dict | None:
    """Return the ``anatomy.json`` that ``vsurgery anatomy import`` wrote here, if any."""
    path = folder / "anatomy.json"
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(record.get("bones"), dict) or not isinstance(record.get("frame"), dict):
            raise ValueError("no 'bones' and 'frame'")
    except (OSError, ValueError, AttributeError) as exc:
        raise InputError(f"{path}: not an anatomy.json written by vsurgery: {exc}") from exc
    return record


def _exported_frame(record: dict) -> AnatomicalFrame:
    frame = record["frame"]
    return AnatomicalFrame(
        origin=frame["origin"],
        distal=frame["distal"],
        radial=frame["radial"],
        dorsal=frame["dorsal"],
        side=frame["side"],
    )


def _exported_points(record: dict) -> dict[str, dict[str, np.ndarray]]:
    # The ends of the long axes are measured again; the importer's own points are kept.
    measured = ("proximal_end", "distal_end")
    return {
        name: {k: np.asarray(v) for k, v in bone.get("points", {}).items() if k not in measured}
        for name, bone in record["bones"].items()
    }
