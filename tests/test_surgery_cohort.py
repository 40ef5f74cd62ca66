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
        ("0.9", "dorsal"),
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


def test_the_smaller_wrists_triquetrum_takes_one_dorsal_screw_not_two(cohort):
    """Under the 17 mm plate's holes the 0.9 wrist's four bones are 8 to 9 mm deep from
    the plate's top, and an 8 mm screw needs 9 mm to end 1 mm short of the far cortex.
    Tilted up to 8 deg, the plate's cones lean toward deeper bone and six screws hold; the
    seventh, in the triquetrum, met its far cortex 8.0 mm from its head (a 7 mm screw, 5.5
    mm of it in bone; neither a 15 to 19 mm plate, a 0.5 mm margin, a cone sampled four
    times finer nor screws across a fusion site reach 6 mm for all seven: measured for
    issue 16). The surgeon leaves that hole empty, as the hamate has one screw too: the
    triquetrum keeps the other, which holds."""
    construct = cohort[("0.9", "dorsal")]
    [implant] = construct.implants
    empty = [name for name, choice in implant.placement.screws.items() if choice.empty]
    assert len(empty) == 1 and empty[0].startswith("triquetrum-")
    assert len(implant.screws) == 6
    held = sorted(bone for screw in implant.screws for bone in screw.holds)
    assert held == ["capitate", "capitate", "hamate", "lunate", "lunate", "triquetrum"]
    table = construct.checks
    [row] = [r for r in table.rows if r.check == "screw hole left empty"]
    assert row.subject == f"dorsal-spider / {empty[0]}" and row.status == "info"
    # The plate keeps its seventh hole, drilled along the hole's axis: 7 holes, each a
    # handle of the plate's surface (genus 7 with the central window: Euler 2 - 2 g).
    assert implant.plate.is_watertight and implant.plate.euler_number == 2 - 2 * 8
    assert "left empty" in construct.history[-1].summary
    # Everything else holds as on the other wrists.
    sweep = [r for r in table.rows if r.check == "impingement in extension"]
    assert [r.value for r in sweep] == ["none", "none"]
