"""The `vsurgery_regions` hook: the wrist's region, and a third party's that the core reads
as it reads the wrist's (bone names and order, long bones, frame, joint kinds, cartilage,
colours), or no region at all."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from vsurgery.anatomy.load import load_anatomy
from vsurgery.errors import InputError
from vsurgery.plugins.types import Region
from vsurgery.report.render import PART_COLOURS, bone_colour
from vsurgery.surgery.state.construct import Construct

#: A third party's knee: two bones, one joint kind that carries the thicker cartilage.
KNEE = """
    from vsurgery import hookimpl
    from vsurgery.anatomy.frame import AnatomicalFrame
    from vsurgery.plugins.types import Region

    SPELLINGS = {"thighbone": "femur", "shin_bone": "tibia"}

    def frame(centroids, long_axes, side=None):
        # Distal from the femur to the tibia, the origin at the tibia's centre.
        return AnatomicalFrame(origin=centroids["tibia"], distal=[0, 0, -1], radial=[1, 0, 0],
                               dorsal=[0, -1, 0], side="right")

    @hookimpl
    def vsurgery_regions():
        yield Region(
            name="knee", description="femur and tibia",
            bones=("tibia", "femur"),
            name_bone=lambda spelling: SPELLINGS.get(spelling.lower()),
            long_bones=("femur", "tibia"),
            frame=frame,
            joint_kind=lambda a, b: "tibiofemoral" if {a, b} == {"femur", "tibia"} else "other",
            cartilage_joints=("tibiofemoral",),
            thick_cartilage_joints=("tibiofemoral",),
            colours={"femur": (0.9, 0.1, 0.1)},
        )
    """
#: The bones' end faces, 16 x 16 mm, face each other 2 mm apart at z = 0 .. 2.
GAP_MM = 2.0
END_FACE_MM2 = 16.0 * 16.0


def _box(centre_z: float) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=(16.0, 16.0, 40.0)).apply_translation([0, 0, centre_z])
    return trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(box.vertices, box.faces, 1.0))


@pytest.fixture
def knee_folder(tmp_path):
    _box(22.0).export(tmp_path / "Thighbone.stl")  # z 2 .. 42
    _box(-20.0).export(tmp_path / "shin_bone.stl")  # z -40 .. 0
    return tmp_path


def test_the_shipped_wrist_is_imported_as_the_wrist_region(installed_registry, shipped_wrist):
    wrist = installed_registry.region("wrist")
    assert shipped_wrist.region.name == "wrist" and shipped_wrist.metadata["region"] == "wrist"
    assert installed_registry.default_region().name == "wrist"  # the one region installed
    assert shipped_wrist.names == wrist.bones  # all fifteen, proximal to distal
    joint = shipped_wrist.joint("lunate", "radius")
    assert joint.name == "radius-lunate" and joint.kind == "radiocarpal"
    assert shipped_wrist.joint("lunate", "capitate").kind == "midcarpal"
    assert wrist.name_bone("os_capitatum") == "capitate" and wrist.name_bone("MC3") == "mc3"


def test_a_third_party_region_names_orders_and_joins_the_bones(registry_with, knee_folder):
    registry = registry_with(KNEE)
    knee = registry.region("knee")
    anatomy = load_anatomy(knee_folder, registry, region="knee")

    assert anatomy.region is knee and anatomy.metadata["region"] == "knee"
    assert anatomy.names == ("tibia", "femur")  # the region's order, not the files'
    [joint] = anatomy.joints
    assert joint.name == "tibia-femur" and joint.kind == "tibiofemoral"
    assert joint.min_gap == pytest.approx(GAP_MM, abs=1e-6)
    assert joint.surface("femur").area == pytest.approx(END_FACE_MM2, rel=1e-6)
    # The region's frame: origin at the tibia's centre of volume, distal toward it.
    np.testing.assert_allclose(anatomy.frame.origin, [0.0, 0.0, -20.0], atol=1e-9)
    np.testing.assert_allclose(anatomy.frame.distal, [0.0, 0.0, -1.0])
    # Long bones get a long axis along the box, pointing distally.
    axis = anatomy.bone("femur").landmarks.long_axis
    assert axis @ anatomy.frame.distal == pytest.approx(1.0, abs=1e-9)

    # The default cartilage covers the region's joint kinds, at the thicker 0.8 mm: the
    # 2 mm joint space holds two such layers (half of it less the 0.05 mm clearance: 0.975).
    construct = Construct.from_anatomy(anatomy)
    assert sorted(layer.bone for layer in construct.cartilage) == ["femur", "tibia"]
    for layer in construct.cartilage:
        assert layer.kind == "tibiofemoral" and layer.nominal == 0.8
        np.testing.assert_allclose(layer.thickness, 0.8)

    assert bone_colour(knee, "femur") == (0.9, 0.1, 0.1)
    assert bone_colour(knee, "tibia") == PART_COLOURS["bone"]


def test_without_a_region_bones_are_named_as_spelt_and_carry_no_cartilage(registry, knee_folder):
    assert registry.names(Region) == [] and registry.default_region() is None
    anatomy = load_anatomy(knee_folder, registry, side="right")
    assert anatomy.region is None and "region" not in anatomy.metadata
    assert sorted(anatomy.names) == ["shin-bone", "thighbone"]
    [joint] = anatomy.joints
    assert joint.kind == "other"
    assert joint.min_gap == pytest.approx(GAP_MM, abs=1e-6)
    assert Construct.from_anatomy(anatomy).cartilage == ()
    assert all(b.landmarks.long_axis is None for b in anatomy)  # no long bones known


def test_a_region_for_an_importer_that_names_its_own_is_refused(installed_registry):
    with pytest.raises(InputError, match="the importer 'wrist' names its own region"):
        load_anatomy("wrist", installed_registry, region="wrist")


def test_the_cli_imports_a_folder_as_the_region_named(
    registry_with, knee_folder, tmp_path, capsys
):
    from vsurgery.cli import main

    registry_with(KNEE)
    out = tmp_path / "knee"
    assert (
        main(["anatomy", "import", str(knee_folder), "--region", "knee", "--out", str(out)]) == 0
    )
    record = json.loads((out / "anatomy.json").read_text())
    assert record["metadata"]["region"] == "knee" and list(record["bones"]) == ["tibia", "femur"]
    assert main(["anatomy", "import", str(knee_folder), "--region", "kne", "--out", str(out)]) == 2
    assert "unknown region 'kne'; did you mean 'knee'?" in capsys.readouterr().err


def test_a_folder_written_by_anatomy_import_reads_back_as_the_region_it_records(
    registry_with, registry, knee_folder, tmp_path
):
    from vsurgery.cli import main

    with_knee = registry_with(KNEE)
    assert with_knee.default_region().name == "wrist"  # the first in hook order
    out = tmp_path / "knee"
    assert (
        main(["anatomy", "import", str(knee_folder), "--region", "knee", "--out", str(out)]) == 0
    )

    # Read back without --region: the knee it records, not the default wrist.
    anatomy = load_anatomy(out, with_knee)
    assert anatomy.region is with_knee.region("knee") and anatomy.metadata["region"] == "knee"
    assert anatomy.names == ("tibia", "femur")
    [joint] = anatomy.joints
    assert joint.kind == "tibiofemoral" and joint.min_gap == pytest.approx(GAP_MM, abs=1e-6)
    # Asked for, another region is taken instead (the wrist names neither bone).
    with pytest.raises(InputError, match=r"bones\.tibia: not a bone's name; bones are radius"):
        load_anatomy(out, with_knee, region="wrist")
    # A recorded region that no plugin provides is named, not replaced by another.
    with pytest.raises(
        InputError,
        match=r"its bones are recorded as of the region 'knee', which no installed plugin "
        r"provides \(regions installed: none\)",
    ):
        load_anatomy(out, registry)
