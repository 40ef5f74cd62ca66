"""The wrist for vsurgery: the wrist as a region (its bones and joints), the shipped wrist,
its ligaments, how its joints are modelled, and the load cases of the four-corner
arthrodesis study.

A plugin distribution discovered through the entry-point group ``vsurgery``, as a third
party would ship one. The hooks here only describe; the work is in the modules
(`vsurgery_wrist.region` for what a wrist has, `vsurgery_wrist.shipped` for the wrist
anatomy, `vsurgery_wrist.ligaments` for its ligaments, `vsurgery_wrist.model` for its FE
model). Forces are in N, angles in degrees.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from vsurgery import hookimpl
from vsurgery.lazy import lazy
from vsurgery.plugins.types import (
    Importer,
    JointModel,
    LigamentSet,
    LoadCase,
    Parameter,
    Region,
    StudyFile,
)
from vsurgery_wrist.region import WRIST

#: The names that mean the shipped wrist wherever a SOURCE is expected.
WRIST_SOURCES = {"wrist": "right", "wrist-right": "right", "wrist-left": "left"}

#: How a solved wrist is read (`vsurgery.report.evaluation`): the axial force through the
#: distal radius and ulna (their supports' reactions), and through the joints of the carpus
#: with the forearm: radioscaphoid (healthy) or the springs in the scaphoid's place (after
#: a scaphoidectomy), radiolunate, and the TFCC (ulna to lunate and triquetrum).
LOAD_SHARES = {
    "radius_ulna": {"radius": ("radius-proximal-end",), "ulna": ("ulna-proximal-end",)},
    "carpus": {
        "radioscaphoid": (("radius", "scaphoid"),),
        "scaphoid-springs": (("radius", "trapezium"), ("radius", "trapezoid")),
        "radiolunate": (("radius", "lunate"),),
        "TFCC": (("ulna", "lunate"), ("ulna", "triquetrum")),
    },
}
#: Cadaver load sharing of the healthy wrist, percent (the reference study's summary of
#: the literature; after FCA it reports only that the scaphoid fossa's share drops sharply
#: and the lunate fossa carries most, so no numbers are compared there).
LOAD_SHARE_LITERATURE = {
    "radius_ulna": ({"radius": 80.0, "ulna": 20.0},),
    "carpus": ({"radioscaphoid": 50.0, "radiolunate": 35.0, "TFCC": 15.0},),
}

#: Maximum-strength grip, axial force on each metacarpal along its primary axis, N, already
#: halved for post-operative strength loss (Faudot et al., arXiv 2201.11475).
GRIP_FORCES_N = {"mc1": 112.8, "mc2": 60.2, "mc3": 53.2, "mc4": 44.0, "mc5": 38.7}


@hookimpl
def vsurgery_regions() -> Iterator[Region]:
    """Yield the wrist: its bones and joints as the core reads them (`vsurgery_wrist.region`)."""
    yield WRIST


@hookimpl
def vsurgery_importers() -> Iterator[Importer]:
    """Yield the shipped wrist (``wrist``, ``wrist-right``, ``wrist-left``)."""
    yield Importer(
        name="wrist",
        description="the shipped wrist: MoBL-ARMS carpals and metacarpals from MyoSuite myo-sim",
        load=lazy("vsurgery_wrist.shipped:load_wrist"),
        accepts=lambda source: str(source) in WRIST_SOURCES,
    )


@hookimpl
def vsurgery_load_cases() -> Iterator[LoadCase]:
    """Yield the study's two load cases: maximum grip and push-up in extension."""
    yield LoadCase(
        name="max-grip",
        description="maximum-strength grip, wrist neutral, axial metacarpal forces",
        parameters=tuple(
            Parameter(
                name=f"{mc}_force",
                default=force,
                unit="N",
                minimum=0.0,
                description=f"axial force on {mc} along its primary axis",
            )
            for mc, force in GRIP_FORCES_N.items()
        ),
        apply=lazy("vsurgery_wrist.model:apply_max_grip"),
    )
    yield LoadCase(
        name="push-up",
        description="push-up from a chair, wrist extended, dorsal forces on lunate and triquetrum",
        parameters=(
            Parameter(
                name="extension",
                default=30.0,
                unit="deg",
                minimum=0.0,
                maximum=60.0,
                description="wrist extension relative to the radius",
            ),
            Parameter(
                name="lunate_force",
                default=100.0,
                unit="N",
                minimum=0.0,
                description="dorsal force on the lunate",
            ),
            Parameter(
                name="triquetrum_force",
                default=100.0,
                unit="N",
                minimum=0.0,
                description="dorsal force on the triquetrum",
            ),
            Parameter(
                name="metacarpals",
                type=str,
                default="free",
                choices=("free", "guided"),
                description="the metacarpals' distal ends free (the study's) or guided along "
                "their long axes, as in the grip (the hand resting on the chair): free, the "
                "hand is held by nothing but the carpus's joints and ligaments",
            ),
        ),
        apply=lazy("vsurgery_wrist.model:apply_push_up"),
        pose=lazy("vsurgery_wrist.model:extension_pose"),
    )


@hookimpl
def vsurgery_joint_models() -> Iterator[JointModel]:
    """Yield how the wrist's joints are modelled (`vsurgery_wrist.model`)."""
    yield JointModel(
        name="wrist-joints",
        description="contact at moving joints, tied CMC and trapezium-trapezoid, TFCC "
        "springs, rigid CMC and radial collateral ligaments, springs after a scaphoidectomy",
        region=WRIST.name,
        parameters=(
            Parameter(
                name="scaphotrapezial",
                type=str,
                default="springs",
                choices=("springs", "contact"),
                description="the scaphotrapezial and scaphotrapezoidal joints on cartilage "
                "springs (default: the shipped wrist's patches there are too small for "
                "meshed layers at 5 mm) or in contact between cartilage layers",
            ),
        ),
        treat=lazy("vsurgery_wrist.model:treat"),
        extras=lazy("vsurgery_wrist.model:extras"),
        load_shares=LOAD_SHARES,
        literature=LOAD_SHARE_LITERATURE,
    )


@hookimpl
def vsurgery_ligament_sets() -> Iterator[LigamentSet]:
    """Yield the wrist's extrinsic and intrinsic carpal ligaments (`vsurgery_wrist.ligaments`)."""
    yield LigamentSet(
        name="wrist-carpal",
        description="extrinsic and intrinsic carpal ligaments, 40-150 N/mm, tension-only",
        region=WRIST.name,
        ligaments=lazy("vsurgery_wrist.ligaments:wrist_ligaments"),
    )


@hookimpl
def vsurgery_studies() -> Iterator[StudyFile]:
    """Yield the reference study: four-corner arthrodesis, dorsal against radial plate."""
    yield StudyFile(
        name="fca",
        description="four-corner arthrodesis: dorsal circular against radial plate, "
        "beside the healthy wrist, under max grip and push-up",
        path=Path(__file__).parent / "studies" / "fca" / "fca.toml",
    )
