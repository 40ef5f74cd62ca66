"""The `vsurgery_load_cases` hook: the wrist's load cases and a third party's."""

import numpy as np


def test_max_grip_declares_the_study_forces(installed_registry):
    grip = installed_registry.load_case("max-grip")
    # Faudot et al. (arXiv 2201.11475): grip forces already halved, N.
    assert grip.resolve() == {
        "mc1_force": 112.8,
        "mc2_force": 60.2,
        "mc3_force": 53.2,
        "mc4_force": 44.0,
        "mc5_force": 38.7,
    }


def test_push_up_is_in_30_degrees_extension(installed_registry):
    assert installed_registry.load_case("push-up").resolve()["extension"] == 30.0


def test_a_third_party_load_case_reaches_the_model(
    registry_with, healthy_construct, coarse_settings
):
    # The worked example of docs/plugin-guide.md: a key pinch on the index metacarpal.
    registry = registry_with("""
        from vsurgery import hookimpl
        from vsurgery.plugins.types import LoadCase, Parameter

        def apply_key_pinch(builder, force):
            builder.fix(builder.end_nodes("radius", "proximal", 3.0))
            builder.fix(builder.end_nodes("ulna", "proximal", 3.0))
            tip = builder.end_nodes("mc2", "distal", 5.0)
            builder.force("mc2-pinch", tip, -force * builder.axis("mc2"))

        @hookimpl
        def vsurgery_load_cases():
            yield LoadCase(
                name="key-pinch", description="key pinch, wrist neutral",
                parameters=(Parameter(name="force", default=50.0, unit="N", minimum=0.0),),
                apply=apply_key_pinch,
            )
        """)
    from vsurgery.model.build import build_model

    built = build_model(healthy_construct, registry, "key-pinch", {"force": 30.0}, coarse_settings)
    [load] = built.model.steps[0].loads
    axis = built.builder.axis("mc2")
    assert np.allclose(load.forces.sum(axis=0), -30.0 * axis, atol=1e-9)
    assert {b.nodes for b in built.model.steps[0].boundaries} == {
        "radius-proximal-end",
        "ulna-proximal-end",
    }
