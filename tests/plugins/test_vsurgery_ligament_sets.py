"""The `vsurgery_ligament_sets` hook: the wrist's ligament set and a third party's."""

import pytest

from vsurgery.plugins.types import LigamentSet


def test_a_third_party_set(registry_with):
    registry = registry_with("""
        from vsurgery import hookimpl
        from vsurgery.plugins.types import LigamentSet

        @hookimpl
        def vsurgery_ligament_sets():
            yield LigamentSet(name="acme-knee", description="knee ligaments", region="knee",
                              ligaments=lambda anatomy: [])
        """)
    knee = registry.ligament_set("acme-knee")
    assert knee.region == "knee" and list(knee.ligaments(None)) == []
    assert registry.entries(LigamentSet)["wrist-carpal"].distribution.name == "vsurgery-wrist"


def test_the_wrist_ligament_set_on_the_shipped_wrist(installed_registry, shipped_wrist):
    from vsurgery.geometry.collision import closest_points

    ligaments = installed_registry.ligament_set("wrist-carpal").ligaments(shipped_wrist)
    assert len(ligaments) == 22
    by_name = {lig.abbreviation: lig for lig in ligaments}
    assert by_name["RSC"].bones == ("radius", "capitate")
    assert by_name["LRL"].bones == ("radius", "lunate")
    for lig in ligaments:
        assert 40.0 <= lig.stiffness <= 150.0 and lig.model == "tension-only-linear"
        assert lig.slack_length == pytest.approx(lig.length())
        for insertion in lig.insertions:
            # The insertion areas lie on their bone's surface.
            surface = shipped_wrist.bone(insertion.bone).mesh
            assert len(insertion.points) >= 5
            assert closest_points(surface, insertion.points).distance.max() < 1e-9
    # The palmar ligaments insert on the palmar side, the dorsal ones dorsally.
    frame = shipped_wrist.frame
    for abbreviation, side in (("LRL", frame.palmar), ("DRC", frame.dorsal)):
        lig = by_name[abbreviation]
        for insertion in lig.insertions:
            centroid = shipped_wrist.bone(insertion.bone).landmarks.centroid
            assert (insertion.centre - centroid) @ side > 0
