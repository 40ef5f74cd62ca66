"""Assemble the shipped wrist: MoBL-ARMS carpals and metacarpals from MyoSuite, in mm.

The carpals and metacarpals come from the installed `myo-sim` package
(`vsurgery_wrist.myosim`), placed at the model's reference pose in the MoBL radius frame.
The pisiform, stored in three pieces with small holes, keeps its main piece with the holes
closed. The distal radius and ulna are synthesised under the carpus
(`vsurgery_wrist.forearm`). With the default shape they and the wrist's joints come
prebuilt with the package (`vsurgery_wrist.prebuilt`); any other shape is synthesised and
kept in the cache (`vsurgery.cache`), about 20 s the first time. The wrist is
model-derived (a generic adult right upper limb), not a CT of one subject.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from vsurgery.anatomy.checks import ImportSettings, check_overlaps, check_surface
from vsurgery.anatomy.frame import AnatomicalFrame, Side
from vsurgery.anatomy.joints import joints_from_arrays
from vsurgery.anatomy.model import Anatomy, JointSettings, Note
from vsurgery.cache import cached_arrays, content_key
from vsurgery.errors import InputError
from vsurgery.geometry import collision, fields
from vsurgery_wrist import WRIST_SOURCES, forearm, myosim, prebuilt
from vsurgery_wrist.forearm import ForearmShape
from vsurgery_wrist.region import WRIST

#: Who to credit for the shipped wrist's surfaces.
CREDITS = (
    "V. Caggiano, H. Wang, G. Durandau, M. Sartori, V. Kumar. MyoSuite: a contact-rich "
    "simulation suite for musculoskeletal motor control. L4DC 2022 (myo-sim, Apache-2.0)",
    "K. R. Saul, X. Hu, C. M. Goehler, M. E. Vidt, M. Daly, A. Velisar, W. M. Murray. "
    "Benchmarking of dynamic simulation predictions in two software platforms using an upper "
    "limb musculoskeletal model. Comput Methods Biomech Biomed Engin 18 (2015) 1445-1458 "
    "(MoBL-ARMS)",
    "K. R. S. Holzbaur, W. M. Murray, S. L. Delp. A model of the upper extremity for "
    "simulating musculoskeletal surgery and analyzing neuromuscular control. Ann Biomed Eng "
    "33 (2005) 829-840",
)

PROVENANCE = (
    "Model-derived wrist, not a CT of one subject: the carpal and metacarpal surfaces of the "
    "MoBL-ARMS upper-limb model as shipped by MyoSuite's myo-sim, assembled at the model's "
    "reference pose (all joint angles 0), right arm, scaled from metres to mm. The distal "
    "radius and ulna are synthesised under the carpus (myo-sim's are placeholders): their "
    "articular surfaces follow the scaphoid, lunate and triquetrum at the set joint gaps."
)


def _forearm(
    surfaces: Mapping[str, trimesh.Trimesh], frame: AnatomicalFrame, shape: ForearmShape
) -> tuple[dict[str, trimesh.Trimesh], dict[str, dict[str, np.ndarray]]]:
    """Return the synthesised radius and ulna and their landmark points, from the cache
    when the carpus, the shape and the code that builds them are unchanged."""
    code = [Path(m.__file__).read_bytes() for m in (forearm, fields, collision)]
    meshes = [a for n in sorted(surfaces) for a in (surfaces[n].vertices, surfaces[n].faces)]
    key = content_key([repr(shape), *code, *meshes])

    def compute() -> dict[str, np.ndarray]:
        return forearm.forearm_to_arrays(*forearm.synthesise_forearm(surfaces, frame, shape))

    return forearm.forearm_from_arrays(cached_arrays("wrist-forearm", key, compute))


def read_carpus() -> tuple[dict[str, trimesh.Trimesh], AnatomicalFrame, list[Note]]:
    """Return the model's carpals and metacarpals checked (mm, by name), the anatomical
    frame of the model, and the log of reading and checking them."""
    placed = myosim.read_wrist()
    log = [Note("info", f"read {len(placed)} bones from myo-sim {myosim.version()}")]
    surfaces: dict[str, trimesh.Trimesh] = {}
    for name, bone in placed.items():
        # The checks close the pisiform's small holes and drop its two loose specks.
        surfaces[name], notes = check_surface(name, bone.mesh, str(bone.source), ImportSettings())
        log.extend(notes)
    frame = AnatomicalFrame(
        origin=surfaces["capitate"].center_mass,
        distal=myosim.DISTAL,
        radial=myosim.RADIAL,
        dorsal=myosim.DORSAL,
        side="right",
    )
    return surfaces, frame, log


def load_wrist(
    source: str | Path = "wrist",
    *,
    side: Side | None = None,
    forearm_shape: ForearmShape | None = None,
    joint_settings: JointSettings | None = None,
    **options: Any,
) -> Anatomy:
    """Return the shipped wrist as an `Anatomy` (15 bones: distal radius and ulna, the
    eight carpals, mc1..mc5; mm).

    `source` is one of `WRIST_SOURCES`; `side` (default: the source's, ``wrist-left`` is
    the left) "left" returns the mirror image of the right wrist; `forearm_shape` sizes the
    synthesised radius and ulna (joint gaps, shaft length, angles). With the default shape
    and joint settings, the forearm and the joints come prebuilt (`vsurgery_wrist.prebuilt`).
    """
    if options:
        raise InputError(
            "the shipped wrist takes the options side, forearm_shape and joint_settings, "
            f"not {sorted(options)}"
        )
    side = side or WRIST_SOURCES.get(str(source), "right")
    shape = forearm_shape or ForearmShape()
    joint_settings = joint_settings or JointSettings()
    surfaces, frame, log = read_carpus()
    ready = prebuilt.load(surfaces, shape, joint_settings)
    if ready is None:
        built, points = _forearm(surfaces, frame, shape)
    else:
        built, points = forearm.forearm_from_arrays(ready)
        log.append(Note("info", f"the forearm and the joints are prebuilt ({prebuilt.DATA.name})"))
    sizes = forearm.measure_forearm(built["radius"], built["ulna"], frame, points)
    log.append(
        Note(
            "info",
            "synthesised the distal radius and ulna: "
            + ", ".join(
                f"{k.removesuffix('_mm').removesuffix('_deg')} {v:.1f} "
                + ("deg" if k.endswith("_deg") else "mm")
                for k, v in sizes.items()
            ),
        )
    )
    settings = ImportSettings()
    for name, mesh in built.items():
        built[name], _ = check_surface(name, mesh, "synthesised", settings)
    log.extend(check_overlaps({**built, **surfaces}, settings))
    meshes = {**built, **surfaces}
    anatomy = Anatomy.from_surfaces(
        meshes,
        frame=frame,
        joint_settings=joint_settings,
        metadata={**metadata(), "forearm_shape": asdict(shape), "forearm_sizes": sizes},
        log=log,
        points=points,
        joints=None if ready is None else joints_from_arrays(ready, meshes, WRIST),
        region=WRIST,
    )
    return anatomy.mirrored() if side == "left" else anatomy


def metadata() -> Mapping[str, Any]:
    """Return the shipped wrist's provenance record."""
    return {
        "source": "wrist",
        "importer": "wrist",
        "region": "wrist",
        "model_derived": True,
        "provenance": PROVENANCE,
        "credits": list(CREDITS),
        "data": f"myo-sim {myosim.version()} ({myosim.models_folder()})",
        "frame": "MoBL radius_r body frame: +x radial, +y proximal, +z dorsal (right arm)",
        "units": "mm",
    }
