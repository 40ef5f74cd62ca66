"""The built-in surgical steps, registered as the `vsurgery_steps` plugin of the core.

Each step is a pure function from one `Construct` to the next that records what it did:

- ``excise``: remove a bone whole, or its part beyond a plane or a pole
  (`vsurgery.surgery.steps.excision`);
- ``realign``: rotate a bone to an angle relative to another in an anatomical plane
  (`vsurgery.surgery.steps.alignment`);
- ``remove_cartilage`` and ``fuse``: prepare and declare an arthrodesis
  (`vsurgery.surgery.steps.fusion`);
- ``place_implant``: an implant plugin by name, with its reaming and drilling
  (`vsurgery.surgery.steps.placement`).
"""

from __future__ import annotations

from collections.abc import Iterator

from vsurgery import hookimpl
from vsurgery.lazy import lazy
from vsurgery.plugins.types import Parameter, SurgicalStep, vector

#: The poles a partial excision can take off: the ends of a bone's long axis.
POLES = ("distal", "proximal", "radial", "ulnar", "dorsal", "palmar")
#: The anatomical planes a realignment measures its angle in.
PLANES = ("sagittal", "coronal", "transverse")


def _bone(description: str) -> Parameter:
    return Parameter(name="bone", type=str, required=True, description=description)


def _bones(description: str) -> Parameter:
    return Parameter(
        name="bones",
        type=list,
        each=Parameter(name="bone", type=str),
        required=True,
        description=description,
    )


PLANE_POINT = vector("plane_point", description="partial excision: a point of the cutting plane")
PLANE_NORMAL = vector(
    "plane_normal",
    direction=True,
    description="partial excision: the plane's normal, into the part removed",
)
#: The overrides a plan may give of an implant's default placement
#: (`vsurgery.surgery.state.implant.Placement.overridden`).
PLACEMENT = (
    vector("origin", description="the plate's origin"),
    vector("shift", description="a shift of the plate's origin"),
    vector("normal", direction=True, description="the plate's normal"),
    vector("long_axis", direction=True, description="the plate's long axis"),
    Parameter(name="spin_deg", unit="deg", description="a turn of the plate about its normal"),
    Parameter(
        name="screws",
        type=dict,
        each=Parameter(
            name="screw",
            type=dict,
            fields=(
                Parameter(name="tilt_deg", unit="deg"),
                Parameter(name="azimuth_deg", unit="deg"),
                Parameter(name="length", unit="mm", minimum=0.0),
                Parameter(
                    name="empty",
                    type=bool,
                    description="leave the hole empty (true) or fill it whatever its "
                    "purchase (false)",
                ),
            ),
        ),
        description="per screw by name: tilt_deg, azimuth_deg, length, empty",
    ),
)


@hookimpl
def vsurgery_steps() -> Iterator[SurgicalStep]:
    """Yield excise, realign, remove_cartilage, fuse and place_implant."""
    yield SurgicalStep(
        name="excise",
        description="remove a bone whole, or its part beyond a plane or a pole",
        parameters=(
            _bone("the bone to excise"),
            Parameter(
                name="pole",
                type=str,
                choices=POLES,
                description="partial excision: the end of the bone's long axis to take off",
            ),
            Parameter(
                name="fraction",
                minimum=0.0,
                maximum=1.0,
                description="partial excision: the share of the bone's length taken off",
            ),
            PLANE_POINT,
            PLANE_NORMAL,
        ),
        apply=lazy("vsurgery.surgery.steps.excision:excise"),
        check=lazy("vsurgery.surgery.steps.excision:check_excise"),
    )
    yield SurgicalStep(
        name="realign",
        description="rotate a bone to an angle relative to another in an anatomical plane",
        parameters=(
            _bone("the bone to rotate"),
            Parameter(
                name="relative_to", type=str, required=True, description="the reference bone"
            ),
            Parameter(
                name="plane",
                type=str,
                default="sagittal",
                choices=PLANES,
                description="the anatomical plane of the angle",
            ),
            Parameter(
                name="angle",
                default=0.0,
                unit="deg",
                minimum=-90.0,
                maximum=90.0,
                description="the target angle (sagittal: positive is extension)",
            ),
            vector(
                "pivot",
                description="the centre of rotation (default: that of the joint's curvature)",
            ),
            Parameter(
                name="overlap_tolerance",
                default=0.1,
                unit="mm",
                minimum=0.0,
                description="the deepest overlap with another bone accepted",
            ),
        ),
        apply=lazy("vsurgery.surgery.steps.alignment:realign"),
        check=lazy("vsurgery.surgery.steps.alignment:check_realign"),
    )
    yield SurgicalStep(
        name="remove_cartilage",
        description="remove the cartilage between a set of bones",
        parameters=(_bones("the bones whose shared cartilage goes"),),
        apply=lazy("vsurgery.surgery.steps.fusion:remove_cartilage"),
    )
    yield SurgicalStep(
        name="fuse",
        description="declare a set of bones one fused block",
        parameters=(
            _bones("the bones to fuse"),
            Parameter(name="name", type=str, description="the block's name"),
        ),
        apply=lazy("vsurgery.surgery.steps.fusion:fuse"),
    )
    yield SurgicalStep(
        name="place_implant",
        description="place an implant plugin by name, with its reaming and drilling",
        parameters=(
            Parameter(
                name="implant", type=str, required=True, description="the implant family's name"
            ),
            Parameter(name="parameters", type=dict, description="the family's parameters"),
            Parameter(
                name="placement",
                type=dict,
                fields=PLACEMENT,
                description="overrides of the default placement",
            ),
            Parameter(name="ream", type=bool, default=True, description="cut the plate's seat"),
            Parameter(name="drill", type=bool, default=True, description="drill the screw holes"),
        ),
        apply=lazy("vsurgery.surgery.steps.placement:place_implant"),
        check=lazy("vsurgery.surgery.steps.placement:check_place_implant"),
        uses_registry=True,
    )
