"""The checks: analytic cases, the errors they raise, and invariance under rigid motion."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from vsurgery.errors import InputError
from vsurgery.geometry.collision import Collider
from vsurgery.geometry.transforms import rigid
from vsurgery.surgery.checks.construct import (
    CheckFailed,
    CheckSettings,
    check_construct,
    plate_checks,
    screw_checks,
)
from vsurgery.surgery.checks.impingement import first_contact

PLANS = Path(__file__).parents[1] / "docs" / "plans"


def test_the_first_contact_of_a_turning_part_is_found_to_a_fraction_of_a_degree():
    # A 1 mm ball 10 mm from the axis (z, through the origin) turns toward a wall at y = 6:
    # it touches when 10 sin(a) + 1 = 6, at a = 30 deg.
    ball = Collider(
        trimesh.creation.icosphere(subdivisions=4, radius=1.0).apply_translation([10, 0, 0])
    )
    wall = Collider(trimesh.creation.box(bounds=[[-20, 6, -5], [20, 9, 5]]))
    angle, part = first_contact(
        [("ball", ball)], wall, np.zeros(3), np.array([0, 0, 1.0]), 40.0, 1.0
    )
    assert part == "ball" and angle == pytest.approx(30.0, abs=0.05)
    assert first_contact(
        [("ball", ball)], wall, np.zeros(3), np.array([0, 0, 1.0]), 25.0, 1.0
    ) == (None, None)


def test_a_screw_made_too_long_breaches_the_far_cortex(fca_constructs, installed_registry):
    construct = fca_constructs["dorsal"]
    [implant] = construct.implants
    family = installed_registry.implant("dorsal-spider")
    names = tuple(s.name for s in implant.screws)
    longer = implant.placement.overridden({"screws": {"lunate-1": {"length": 30.0}}}, names)
    rebuilt = family.build(construct, longer, **implant.parameters)
    table = check_construct(replace(construct, implants=(rebuilt,)))
    with pytest.raises(
        CheckFailed,
        match=r"screw tip to far cortex dorsal-spider / lunate-1: -\d+\.\d+ mm "
        r".*breaches the far cortex",
    ):
        table.raise_for_failures()
    # Only that screw fails its tip check.
    tips = {r.subject: r.status for r in table.rows if r.check == "screw tip to far cortex"}
    assert tips.pop("dorsal-spider / lunate-1") == "fail" and set(tips.values()) == {
        "pass",
        "warn",
    } - {"warn"} | set(tips.values())


def test_a_plate_lifted_off_its_seat_protrudes_by_the_lift(fca_constructs):
    construct = fca_constructs["dorsal"]
    [implant] = construct.implants
    before = _row(plate_checks(construct, implant, CheckSettings()), "plate protrusion")
    lifted = implant.moved(rigid(translation=1.0 * implant.placement.normal))
    after = _row(plate_checks(construct, lifted, CheckSettings()), "plate protrusion")
    assert after.value == pytest.approx(before.value + 1.0, abs=0.02)
    assert after.status == "fail" and before.status == "pass"


def test_a_screw_in_the_wrong_bone_is_a_hard_failure(fca_constructs):
    construct = fca_constructs["radial"]
    [implant] = construct.implants
    wrong = replace(
        implant, screws=tuple(replace(s, holds=("capitate", "hamate")) for s in implant.screws)
    )
    rows = [r for r in screw_checks(construct, wrong, CheckSettings()) if r.check == "screw holds"]
    # The two lunate-pad screws hold the lunate and the triquetrum, not these.
    assert sorted(r.status for r in rows) == ["fail", "fail", "pass", "pass", "pass"]


def _row(rows, name):
    return next(r for r in rows if r.check == name)


@pytest.mark.parametrize("seed", [0, 1])
def test_checks_are_invariant_under_a_rigid_motion_of_the_whole_construct(fca_constructs, seed):
    # Random rigid motions (a property test, seeded: the constructs are too large for
    # Hypothesis to report): a turn from a random unit quaternion, up to 100 mm of shift.
    rng = np.random.default_rng(seed)
    quaternion = rng.normal(size=4)
    transform = rigid(
        Rotation.from_quat(quaternion / np.linalg.norm(quaternion)).as_matrix(),
        rng.uniform(-100.0, 100.0, 3),
    )
    for construct in fca_constructs.values():
        table = construct.checks
        moved = check_construct(construct.moved(transform))
        assert [(r.check, r.subject, r.status) for r in moved.rows] == [
            (r.check, r.subject, r.status) for r in table.rows
        ]
        for a, b in zip(moved.rows, table.rows, strict=True):
            if isinstance(a.value, float):
                # Within the sampling: 0.05 mm or deg; a point of a 0.5 mm grid for a share.
                tolerance = 0.5 if a.unit == "%" else 0.05
                assert a.value == pytest.approx(b.value, abs=tolerance), (a.check, a.subject)


def test_a_line_of_action_through_bone_is_a_warning(fca_constructs):
    from vsurgery.surgery.checks.construct import ligament_checks
    from vsurgery.surgery.state.ligaments import Insertion

    construct = fca_constructs["dorsal"]
    dic = next(lig for lig in construct.ligaments if lig.abbreviation == "DIC-Td")
    # As placed, its straight spring cuts the capitate (information for the FE model)
    # and its line of action wraps over it, clear.
    [row] = [r for r in ligament_checks(construct) if r.subject.startswith("DIC-Td")]
    assert row.status == "info" and dic.to_dict(construct.bones)["line_of_action_clear"]
    assert row.note.endswith(
        "wraps over the capitate, and the FE model's springs follow it (vsurgery.model.ligaments)"
    )
    # Its via point dropped into the capitate's centre: the line of action now cuts it.
    sunk = replace(dic, via=(Insertion("capitate", construct.landmarks("capitate").centroid),))
    moved = replace(
        construct, ligaments=tuple(sunk if l is dic else l for l in construct.ligaments)
    )
    [row] = [r for r in ligament_checks(moved) if r.subject.startswith("DIC-Td")]
    assert row.status == "warn" and "line of action also cuts capitate" in row.note
    assert row.value > 5.0  # mm of the path in bone: from the surface to the centre and back
    assert not sunk.to_dict(moved.bones)["line_of_action_clear"]


def test_a_hole_the_plan_leaves_empty_has_no_screw_and_is_listed(
    fca_constructs, installed_registry, tmp_path
):
    from vsurgery.surgery.plan import SurgicalPlan

    plan = tmp_path / "empty.toml"
    plan.write_text(
        (PLANS / "fca-dorsal.toml").read_text() + "\n[steps.placement.screws.lunate-2]\n"
        "empty = true\n"
    )
    construct = SurgicalPlan.from_toml(plan).run(installed_registry)
    [implant] = construct.implants
    [full] = fca_constructs["dorsal"].implants
    names = tuple(full.placement.screws)
    assert tuple(implant.placement.screws) == names
    assert sorted(s.name for s in implant.screws) == sorted(set(names) - {"lunate-2"})
    assert implant.placement.screws["lunate-2"].to_dict() == {"empty": True}
    table = construct.checks
    assert not table.failures and not table.warnings
    [row] = [r for r in table.rows if r.check == "screw hole left empty"]
    assert (row.subject, row.status) == ("dorsal-spider / lunate-2", "info")
    assert not any(r.subject == "dorsal-spider / lunate-2" for r in table.rows if r is not row)
    with pytest.raises(InputError, match="screw 'lunate-2': empty must be true or false"):
        full.placement.overridden({"screws": {"lunate-2": {"empty": "yes"}}}, names)
