"""The built-in importers: a folder of surface files and a label-map volume.

A built-in plugin module (`vsurgery.plugins.manager.BUILTIN_PLUGINS`); the work is in
`vsurgery.anatomy.surface_folder` and `vsurgery.anatomy.label_map`, imported when used.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from vsurgery import hookimpl
from vsurgery.lazy import lazy
from vsurgery.plugins.types import Importer

#: File suffixes each importer reads (checked here, cheaply, before any heavy import).
LABEL_MAP_SUFFIXES = (".nii", ".nii.gz", ".nrrd", ".nhdr")
SURFACE_SUFFIXES = (".stl", ".ply", ".obj", ".off")


def _is_surface_folder(source: str) -> bool:
    folder = Path(source)
    return folder.is_dir() and any(
        p.suffix.lower() in SURFACE_SUFFIXES for p in folder.iterdir() if p.is_file()
    )


def _is_label_map(source: str) -> bool:
    return str(source).lower().endswith(LABEL_MAP_SUFFIXES) and Path(source).is_file()


@hookimpl
def vsurgery_importers() -> Iterator[Importer]:
    """Yield the surface-folder and label-map importers."""
    yield Importer(
        name="surface-folder",
        description="a folder of one STL/PLY/OBJ/OFF surface per bone, named by file or mapping",
        load=lazy("vsurgery.anatomy.surface_folder:load_folder"),
        accepts=_is_surface_folder,
        uses_region=True,
        recorded_region=lazy("vsurgery.anatomy.surface_folder:recorded_region"),
    )
    yield Importer(
        name="label-map",
        description="a NIfTI or NRRD label map with a label table, meshed by marching cubes",
        load=lazy("vsurgery.anatomy.label_map:load_label_map"),
        accepts=_is_label_map,
        uses_region=True,
    )
