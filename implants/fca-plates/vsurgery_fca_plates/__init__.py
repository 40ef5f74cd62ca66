"""Four-corner arthrodesis plates: the dorsal spider plate and the radial offset plate.

A plugin distribution discovered through the entry-point group ``vsurgery``, as a third
party would ship one. The hook only describes the two families; the geometry is in
`vsurgery_fca_plates.spider` and `vsurgery_fca_plates.radial`, imported on first use.
Lengths in mm, angles in degrees.
"""

from __future__ import annotations

from collections.abc import Iterator

from vsurgery import hookimpl
from vsurgery.lazy import lazy
from vsurgery.plugins.types import ImplantFamily, Parameter


def _common(thickness: float) -> tuple[Parameter, ...]:
    return (
        Parameter(
            name="thickness",
            default=thickness,
            unit="mm",
            minimum=1.0,
            maximum=2.5,
            description="plate thickness (titanium grade 4)",
        ),
        Parameter(
            name="screw_margin",
            default=1.0,
            unit="mm",
            minimum=0.0,
            maximum=4.0,
            description="how far short of the far cortex the screws end",
        ),
        Parameter(
            name="ream_clearance",
            default=0.5,
            unit="mm",
            minimum=0.0,
            maximum=2.0,
            description="how much wider than the plate the seat is cut",
        ),
    )


@hookimpl
def vsurgery_implants() -> Iterator[ImplantFamily]:
    """Yield the dorsal spider plate and the radial offset plate."""
    yield ImplantFamily(
        name="dorsal-spider",
        description="circular dorsal plate over lunate, capitate, hamate, triquetrum; 7 screws",
        parameters=(
            Parameter(
                name="diameter",
                default=17.0,
                unit="mm",
                minimum=15.0,
                maximum=24.0,
                description="outer diameter",
            ),
            Parameter(
                name="window",
                default=5.0,
                unit="mm",
                minimum=3.0,
                maximum=10.0,
                description="diameter of the central window (bone graft)",
            ),
            Parameter(
                name="dome_radius",
                default=30.0,
                unit="mm",
                minimum=15.0,
                maximum=1000.0,
                description="radius of the plate's dorsal convexity (1000: nearly flat)",
            ),
            Parameter(
                name="flush_tolerance",
                default=0.3,
                unit="mm",
                minimum=0.0,
                maximum=1.0,
                description="how far the plate may stand above the original dorsal surface",
            ),
            *_common(1.5),
        ),
        place=lazy("vsurgery_fca_plates.spider:place"),
        build=lazy("vsurgery_fca_plates.spider:build"),
    )
    yield ImplantFamily(
        name="radial-offset",
        description="radial plate on lunate and capitate, offset to follow the lunate; 5 screws",
        parameters=(
            Parameter(
                name="offset",
                default=2.5,
                unit="mm",
                minimum=0.0,
                maximum=5.0,
                description="step of the lunate pad toward the bone, below the capitate pad",
            ),
            Parameter(
                name="pad_spacing",
                default=8.5,
                unit="mm",
                minimum=7.0,
                maximum=16.0,
                description="distance between the lunate and capitate pads' centres",
            ),
            *_common(1.6),
        ),
        place=lazy("vsurgery_fca_plates.radial:place"),
        build=lazy("vsurgery_fca_plates.radial:build"),
    )
