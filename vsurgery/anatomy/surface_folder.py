"""Read a folder of surface files, one bone per file (STL, PLY, OBJ, OFF).

Bones are named from the file names by the anatomy's region (`Region.name_bone`: the
wrist's knows ``Lunate_R.stl``, ``os_capitatum.ply``, ``MC3.obj``, ``third_metacarpal.off``;
`vsurgery.anatomy.model.bone_name`), or from a
mapping file: ``mapping.json`` / ``mapping.toml`` in the folder, or one given, mapping file
names to bone names (``{"seg_07.stl": "lunate"}``; a bone name of ``""`` or ``"ignore"``
skips the file). A surface file that names no bone is reported in the log, never silently
dropped; two files for one bone are an error. A folder written by ``vsurgery anatomy
import`` holds ``anatomy.json``: its file names, frame, landmark points and metadata (the
provenance) are read back with the surfaces, and the region it records is the one its
bones are read as unless another is asked for (`recorded_region`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import trimesh

from vsurgery.anatomy.checks import ImportSettings, checked_anatomy
from vsurgery.anatomy.frame import AnatomicalFrame, Side
from vsurgery.anatomy.importers import SURFACE_SUFFIXES
from vsurgery.anatomy.model import Anatomy, JointSettings, Note, bone_name, bone_names
from vsurgery.errors import AnatomyError, InputError
from vsurgery.plugins.types import Parameter, Region, vector
from vsurgery.schema import read_json, read_toml

MAPPING_FILES = ("mapping.json", "mapping.toml")
SKIP = ("", "ignore", "skip")


def surface_files(folder: Path) -> list[Path]:
    """Return the surface files directly in `folder`, sorted by name."""
    return sorted(
        p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in SURFACE_SUFFIXES
    )


#: A mapping file: file names mapped to bone names (or to "ignore").
MAPPING = Parameter(
    name="mapping",
    type=dict,
    each=Parameter(name="bone", type=str),
    description="file names mapped to bone names",
)
#: What ``vsurgery anatomy import`` writes into ``anatomy.json`` (`anatomy_record`): the
#: files, frame, points and metadata are read back; the rest is for the reader.
ANATOMY_RECORD = Parameter(
    name="anatomy.json",
    type=dict,
    fields=(
        Parameter(name="vsurgery", type=str),
        Parameter(name="units", type=str, choices=("mm",)),
        Parameter(name="metadata", type=dict),
        Parameter(
            name="frame",
            type=dict,
            required=True,
            fields=(
                Parameter(name="side", type=str, required=True, choices=("right", "left")),
                vector("origin", required=True),
                *(
                    vector(axis, unit="-", direction=True, required=True)
                    for axis in ("distal", "radial", "dorsal")
                ),
            ),
        ),
        Parameter(
            name="bones",
            type=dict,
            required=True,
            each=Parameter(
                name="bone",
                type=dict,
                fields=(
                    Parameter(name="file", type=str, required=True),
                    Parameter(name="points", type=dict, each=vector("point")),
                    Parameter(name="triangles", type=int, minimum=0),
                    Parameter(name="volume_mm3", unit="mm^3"),
                    Parameter(name="area_mm2", unit="mm^2"),
                    vector("centroid"),
                    Parameter(name="inertia_axes", type=list),
                    vector("long_axis", unit="-", direction=True),
                ),
            ),
        ),
        Parameter(name="joint_settings", type=dict),
        Parameter(name="joints", type=list),
        Parameter(name="log", type=list),
    ),
)


def read_mapping(path: Path, region: Region | None = None) -> dict[str, str]:
    """Return a mapping file's {file name: bone name}, checking the bone names against
    `region`'s."""
    file = (
        read_toml(path, "mapping file")
        if path.suffix == ".toml"
        else read_json(path, "mapping file")
    )
    file.check(MAPPING)
    mapping = {}
    for file_name, bone in file.data.items():
        name = bone if bone in SKIP else bone_name(bone, region)
        if name is None:
            raise file.error(
                f"{bone!r} (for {file_name}) is not a bone; bones are {bone_names(region)}",
                (file_name,),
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
    faces = np.asarray(loaded.faces)
    bad = np.flatnonzero(np.any((faces < 0) | (faces >= len(loaded.vertices)), axis=1))
    if len(bad):
        corner = faces[bad[0]][(faces[bad[0]] < 0) | (faces[bad[0]] >= len(loaded.vertices))][0]
        raise AnatomyError(
            f"{path}: face {bad[0]} (counted from 0) uses vertex {corner}, but the file "
            f"holds {len(loaded.vertices)} vertices (0 to {len(loaded.vertices) - 1}); "
            f"{len(bad)} face(s) do so: the file is corrupt, export it again"
        )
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
    region: Region | None = None,
) -> Anatomy:
    """Return the anatomy of the surface files in folder `source` (see the module)."""
    folder = Path(source)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a folder")
    if isinstance(mapping, Mapping):
        given = {k: (v if v in SKIP else bone_name(v, region) or v) for k, v in mapping.items()}
    else:
        path = (
            Path(mapping)
            if mapping
            else next((folder / m for m in MAPPING_FILES if (folder / m).is_file()), None)
        )
        given = read_mapping(path, region) if path else {}
    record = _exported_record(folder, region) if mapping is None else None
    if record is not None:
        given = {bone["file"]: name for name, bone in record["bones"].items()}
    log: list[Note] = []
    chosen: dict[str, Path] = {}
    duplicates: dict[str, list[str]] = {}
    for path in surface_files(folder):
        name = given[path.name] if path.name in given else bone_name(path.stem, region)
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
        region=region,
        metadata=metadata,
        log=log,
        require=require,
    )


def recorded_region(source: str) -> str | None:
    """Return the name of the region that the ``anatomy.json`` which ``vsurgery anatomy
    import`` wrote in folder `source` records (its metadata's ``region``), or None where
    the folder has none or it records none."""
    path = Path(source) / "anatomy.json"
    if not path.is_file():
        return None
    record = read_json(path, "import record")
    record.check(ANATOMY_RECORD)
    region = record.data.get("metadata", {}).get("region")
    if region is not None and not isinstance(region, str):
        raise record.error(
            f"metadata.region is {region!r}; expected a region's name", ("metadata", "region")
        )
    return region


def _exported_record(folder: Path, region: Region | None) -> dict | None:
    """Return the ``anatomy.json`` that ``vsurgery anatomy import`` wrote here, if any,
    checked against `ANATOMY_RECORD`: its bones named, each with its file in the folder."""
    path = folder / "anatomy.json"
    if not path.is_file():
        return None
    record = read_json(path, "import record")
    record.check(ANATOMY_RECORD)
    for name, bone in record.data["bones"].items():
        if bone_name(name, region) != name:
            raise record.error(
                f"bones.{name}: not a bone's name; bones are {bone_names(region)}",
                ("bones", name),
            )
        if not (folder / bone["file"]).is_file():
            raise record.error(
                f"bones.{name}.file: {bone['file']} is not in the folder", ("bones", name, "file")
            )
    try:
        _exported_frame(record.data)
    except AnatomyError as exc:
        raise record.error(str(exc), ("frame",)) from None
    return record.data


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
