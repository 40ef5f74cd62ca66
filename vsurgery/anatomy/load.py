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

from vsurgery.anatomy.model import Anatomy
from vsurgery.errors import InputError
from vsurgery.plugins.registry import Registry
from vsurgery.plugins.types import Importer


def find_importer(source: str | Path, registry: Registry, importer: str | None = None) -> Importer:
    """Return the importer called `importer`, or the first that accepts `source`."""
    if importer is not None:
        return registry.importer(importer)
    for candidate in registry.descriptors(Importer):
        if candidate.accepts(str(source)):
            return candidate
    raise InputError(
        f"no importer reads {str(source)!r}: expected 'wrist' (the shipped wrist), a folder of "
        f"surface files, or a label map (.nii, .nii.gz, .nrrd); importers installed: "
        f"{', '.join(registry.names(Importer)) or 'none'}"
    )


def load_anatomy(
    source: str | Path,
    registry: Registry,
    importer: str | None = None,
    **options: Any,
) -> Anatomy:
    """Return the anatomy read from `source` by the importer of `registry` that accepts it
    (or the one called `importer`), with `options` passed to it."""
    chosen = find_importer(source, registry, importer)
    anatomy = chosen.load(source, **options)
    if not isinstance(anatomy, Anatomy):
        raise InputError(
            f"importer {chosen.name!r} returned {type(anatomy).__name__}, not an Anatomy"
        )
    return anatomy
