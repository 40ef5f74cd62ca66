"""Load an anatomy from any source an installed importer accepts.

``load_anatomy("wrist", registry)`` gives the shipped wrist, ``load_anatomy("scans/patient7/",
registry)`` a folder of surface files, ``load_anatomy("hand.nii.gz", registry, labels={...})``
a label map: the first importer whose `accepts` says yes reads it, or `importer=` names one.
Importers are asked in the order of the hook call (plugins registered later first, so an
installed importer is asked before the built-in ones; ``tryfirst``/``trylast`` move one).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from vsurgery.anatomy.importers import SURFACE_SUFFIXES
from vsurgery.anatomy.model import Anatomy
from vsurgery.errors import InputError, UnknownNameError
from vsurgery.plugins.registry import Registry
from vsurgery.plugins.types import Importer, Region


def find_importer(source: str | Path, registry: Registry, importer: str | None = None) -> Importer:
    """Return the importer called `importer`, or the first that accepts `source`."""
    if importer is not None:
        return registry.importer(importer)
    for candidate in registry.descriptors(Importer):
        if candidate.accepts(str(source)):
            return candidate
    installed = f"importers installed: {', '.join(registry.names(Importer)) or 'none'}"
    path = Path(source)
    if path.is_dir():
        raise InputError(
            f"{source}: the folder holds no surface file ({', '.join(SURFACE_SUFFIXES)}) and "
            f"no importer reads it; {installed}"
        )
    if path.is_file():
        raise InputError(
            f"{source}: no installed importer reads {''.join(path.suffixes) or 'such'} files; "
            f"expected a label map (.nii, .nii.gz, .nrrd) or a folder of surface files; "
            f"{installed}"
        )
    if looks_like_path(source):
        raise InputError(f"{source}: no such file or folder")
    raise InputError(
        f"no importer reads {str(source)!r}: expected a name an installed importer knows, a "
        f"folder of surface files, or a label map (.nii, .nii.gz, .nrrd); {installed}"
    )


def looks_like_path(source: str | Path) -> bool:
    """Whether `source` is meant as a path (it has a folder or a suffix), not a name such
    as ``wrist`` that an importer knows."""
    path = Path(source)
    return len(path.parts) > 1 or bool(path.suffix) or str(source).startswith(".")


def load_anatomy(
    source: str | Path,
    registry: Registry,
    importer: str | None = None,
    region: str | None = None,
    **options: Any,
) -> Anatomy:
    """Return the anatomy read from `source` by the importer of `registry` that accepts it
    (or the one called `importer`), with `options` passed to it. An importer that names
    the bones of any region (`Importer.uses_region`) is given the `Region` called `region`,
    else the one `source` records (`Importer.recorded_region`: a folder that ``vsurgery
    anatomy import`` wrote), else the registry's default one."""
    chosen = find_importer(source, registry, importer)
    if chosen.uses_region:
        options["region"] = _region(source, registry, chosen, region)
    elif region:
        raise InputError(
            f"{source}: the importer {chosen.name!r} names its own region; region "
            f"{region!r} is not for it"
        )
    anatomy = chosen.load(source, **options)
    if not isinstance(anatomy, Anatomy):
        raise InputError(
            f"importer {chosen.name!r} returned {type(anatomy).__name__}, not an Anatomy"
        )
    return anatomy


def _region(
    source: str | Path, registry: Registry, importer: Importer, name: str | None
) -> Region | None:
    """Return the region `importer` is to read `source` as: the one called `name`, else
    the one `source` records, else the registry's default one."""
    if name:
        return registry.region(name)
    recorded = importer.recorded_region(str(source))
    if recorded is None:
        return registry.default_region()
    try:
        return registry.region(recorded)
    except UnknownNameError:
        installed = ", ".join(registry.names(Region)) or "none"
        raise InputError(
            f"{source}: its bones are recorded as of the region {recorded!r}, which no "
            f"installed plugin provides (regions installed: {installed}); install the "
            "region's plugin, or give --region NAME to read them as another"
        ) from None
