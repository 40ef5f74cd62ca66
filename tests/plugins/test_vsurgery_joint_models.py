"""The `vsurgery_joint_models` hook: the wrist's joint model and a third party's."""

from __future__ import annotations

from vsurgery.model.joints import default_treatment, treatments


def test_the_wrist_ties_its_cmc_joints_and_springs_its_tfcc(installed_registry, healthy_construct):
    wrist = installed_registry.joint_model("wrist-joints")
    assert wrist.region == "wrist"
    treated = treatments(healthy_construct, wrist)
    assert treated["capitate-mc3"] == "tie" and treated["trapezium-trapezoid"] == "tie"
    assert treated["ulna-lunate"] == "none"  # the TFCC springs stand for it
    assert treated["radius-lunate"] == "contact" and treated["lunate-capitate"] == "contact"


def test_after_fusion_the_defaults_tie_the_fused_bones(fca_constructs):
    construct = fca_constructs["dorsal"]
    joints = {j.name: j for j in construct.anatomy.joints}
    assert default_treatment(joints["lunate-capitate"], construct) == "fused"
    assert default_treatment(joints["radius-lunate"], construct) == "contact"


def test_a_third_party_joint_model_changes_a_treatment(registry_with, healthy_construct):
    registry = registry_with("""
        from vsurgery import hookimpl
        from vsurgery.plugins.types import JointModel

        @hookimpl
        def vsurgery_joint_models():
            yield JointModel(
                name="stiff-wrist", description="every joint tied", region="elsewhere",
                treat=lambda joint, construct: "tie",
            )
        """)
    stiff = registry.joint_model("stiff-wrist")
    assert set(treatments(healthy_construct, stiff).values()) == {"tie"}
