"""The two constructs on other patients: the left wrist and the shipped wrist made 10 %
smaller and larger, run from the same plan files (a cohort study relies on the placement
working on every patient, not on one)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from vsurgery.surgery.plan import SurgicalPlan

PLANS = Path(__file__).parents[1] / "docs" / "plans"


@pytest.fixture(scope="module")
def cohort(shipped_wrist):
    from vsurgery.anatomy import load_anatomy
    from vsurgery.plugins.manager import get_plugin_manager
    from vsurgery.plugins.registry import Registry

    registry = Registry(get_plugin_manager(autoload=True))
    wrists = {
        "left": load_anatomy("wrist-left", registry),
        "0.9": shipped_wrist.scaled(0.9),
        "1.1": shipped_wrist.scaled(1.1),
    }
    return {
        (patient, name): replace(
            SurgicalPlan.from_toml(PLANS / f"fca-{name}.toml"), anatomy=wrist
        ).run(registry)
        for patient, wrist in wrists.items()
        for name in ("dorsal", "radial")
    }


@pytest.mark.parametrize(
    ("patient", "name"),
    [
        ("left", "dorsal"),
        ("left", "radial"),
        ("0.9", "radial"),
        ("1.1", "dorsal"),
        ("1.1", "radial"),
    ],
)
def test_a_surgeon_accepts_the_construct(cohort, surgeon_accepts, patient, name):
    surgeon_accepts(cohort[(patient, name)])


def test_the_left_wrist_gets_the_right_wrists_construct_mirrored(cohort, fca_constructs):
    for name in ("dorsal", "radial"):
        left, right = cohort[("left", name)], fca_constructs[name]
        # Screw for screw the same bones held; the plate where the mirror puts it: its
        # centre at the same anatomical coordinates within a millimetre.
        [l_plate], [r_plate] = left.implants, right.implants
        assert sorted(s.holds for s in l_plate.screws) == sorted(s.holds for s in r_plate.screws)
        l_centre = left.frame.to_local(l_plate.placement.origin[None])[0]
        r_centre = right.frame.to_local(r_plate.placement.origin[None])[0]
        assert abs(l_centre - r_centre).max() < 1.0, name


def test_the_smaller_wrist_is_too_thin_for_every_dorsal_screw(cohort, shafts_in_bone):
    """Not what issue 16 asks, and said here so that it cannot pass unnoticed: under the
    17 mm plate's holes the 0.9 wrist's four bones are 8 to 9 mm deep from the plate's top,
    and an 8 mm screw needs 9 mm to end 1 mm short of the far cortex. At the least-reaming
    tilt the best layout held four of the seven screws (the three others had 4.2 to 5.5 mm
    of bone); tilted up to 8 deg further, the plate's cones lean toward deeper bone
    and six hold. The seventh, in the triquetrum, meets its far cortex 8.0 mm from its
    head: a 7 mm screw, 5.5 mm of it in bone. (Neither a 15 to 19 mm plate, a 0.5 mm
    margin, a cone sampled four times finer nor screws across a fusion site reach 6 mm
    for all seven either: measured for issue 16.)"""
    construct = cohort[("0.9", "dorsal")]
    table = construct.checks
    assert not table.failures
    assert {r.check for r in table.warnings} == {"screw purchase"}
    [short] = [r for r in table.rows if r.check == "screw purchase" and r.status == "warn"]
    assert 5.0 <= short.value < 6.0
    [implant] = construct.implants
    held = [inside >= 6.0 and share >= 0.6 for inside, share in shafts_in_bone(construct, implant)]
    assert sum(held) == 6
    # Everything else holds as on the other wrists.
    sweep = [r for r in table.rows if r.check == "impingement in extension"]
    assert [r.value for r in sweep] == ["none", "none"]
