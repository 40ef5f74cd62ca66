"""Write an FE model's files: model.inp, model.vtu and model.json, all or none.

`model.vtu` carries, per cell, integer codes of its part, region and material
(``part``, ``region``, ``material``), with the names each code stands for in model.json
(``vtu_codes``), and the deck's element numbers; ParaView colours a model by any of them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from vsurgery.fe.deck.writer import write_deck
from vsurgery.fe.vtk import write_vtu
from vsurgery.io import atomic_write_text, write_json
from vsurgery.model.build import BuiltModel
from vsurgery.model.summary import model_summary


def cell_codes(built: BuiltModel) -> tuple[dict[str, np.ndarray], dict[str, list[str]]]:
    """Return the per-cell codes of part, region and material (global element order) and
    the names each code stands for."""
    model = built.model
    names: dict[str, list[str]] = {"part": [], "region": [], "material": []}
    codes: dict[str, list[np.ndarray]] = {key: [] for key in names}
    for block in model.blocks:
        values = {
            "part": block.part,
            "region": block.region,
            "material": model.block_material(block).name,
        }
        for key, value in values.items():
            if value not in names[key]:
                names[key].append(value)
            codes[key].append(np.full(len(block), names[key].index(value), dtype=np.int32))
    return {k: np.concatenate(v) for k, v in codes.items()}, names


def write_model(built: BuiltModel, folder: Path, source: Mapping[str, Any] | None = None) -> dict:
    """Write model.inp, model.vtu and model.json of `built` into `folder` (the staging
    folder of an open `vsurgery.io.OutputFolder`: all three appear together or none);
    return model.json's data."""
    summary = model_summary(built)
    codes, names = cell_codes(built)
    summary["vtu_codes"] = names
    if source is not None:
        summary["source"] = dict(source)
    atomic_write_text(folder / "model.inp", write_deck(built.model, built.materials))
    write_vtu(built.model, folder / "model.vtu", cell_data=codes)
    write_json(folder / "model.json", summary)
    return summary
