"""The `vsurgery_ligament_models` hook: constitutive models and ligament sets."""

import numpy as np
import pytest

from vsurgery.plugins.types import LigamentModel, LigamentSet


def test_a_third_party_model_and_set_from_one_hook(registry_with):
    registry = registry_with("""
        import numpy as np
        from vsurgery import hookimpl
        from vsurgery.plugins.types import LigamentModel, LigamentSet, Parameter

        @hookimpl
        def vsurgery_ligament_models():
            yield LigamentModel(name="acme-linear", description="tension-only linear",
                                parameters=(Parameter(name="stiffness", default=100.0,
                                                      unit="N/mm", minimum=0.0),),
                                force=lambda s, stiffness: stiffness * np.maximum(s, 0.0))
            yield LigamentSet(name="acme-knee", description="knee ligaments", region="knee",
                              ligaments=lambda anatomy: [])
        """)
    model = registry.ligament_model("acme-linear")
    force = model.force(np.array([-0.5, 0.0, 0.2]), **model.resolve())
    np.testing.assert_allclose(force, [0.0, 0.0, 20.0])
    assert registry.ligament_set("acme-knee").region == "knee"
    assert "acme-linear" in registry.names(LigamentModel)
    assert "acme-linear" not in registry.names(LigamentSet)


def test_the_built_in_laws_are_tension_only():
    from vsurgery.fe.ligament_models import tension_only_linear, tension_only_toe

    stretch = np.array([-1.0, 0.0, 0.3, 0.6, 1.6])
    np.testing.assert_allclose(tension_only_linear(stretch, 100.0), [0, 0, 30, 60, 160])
    # Toe to 0.6 mm: k d^2 / (2 d_t), then k (d - d_t / 2): 7.5, 30, 130 N at k = 100 N/mm.
    np.testing.assert_allclose(tension_only_toe(stretch, 100.0, 0.6), [0, 0, 7.5, 30, 130])
    # Value and slope continuous where the toe ends.
    h = 1e-6
    left = (tension_only_toe(0.6, 100.0, 0.6) - tension_only_toe(0.6 - h, 100.0, 0.6)) / h
    assert left == pytest.approx(100.0, rel=1e-4)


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
