"""Label maps: two touching ellipsoids of known volume, in images whose affine rotates,
scales unevenly and shifts, come back as closed surfaces in world coordinates (mm)."""

from __future__ import annotations

import json

import nibabel
import nrrd
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vsurgery.anatomy.label_map import read_label_table
from vsurgery.anatomy.load import load_anatomy
from vsurgery.errors import AnatomyError, InputError

SHAPE = (64, 52, 40)
SPACING = np.array([0.5, 0.6, 0.8])  # mm
SEMI_AXES = np.array([6.0, 4.0, 3.0])  # mm
VOLUME = 4.0 / 3.0 * np.pi * SEMI_AXES.prod()  # 301.6 mm^3


@pytest.fixture
def registry(installed_registry):
    """The wrist installed: the built-in importers name the bones as its region does
    (``Lunate_R``, ``os_capitatum``, ``MC3``) and order them proximal to distal."""
    return installed_registry


def affine() -> np.ndarray:
    transform = np.eye(4)
    rotation = Rotation.from_euler("xyz", [20, -10, 35], degrees=True).as_matrix()
    transform[:3, :3] = rotation @ np.diag(SPACING)
    transform[:3, 3] = [10.0, -20.0, 5.0]
    return transform


def ellipsoids() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Labels 1 and 2: ellipsoids touching at one point, centres 12 mm apart in world x."""
    a = affine()
    index = np.stack(np.meshgrid(*[np.arange(n) for n in SHAPE], indexing="ij"), axis=-1)
    world = index @ a[:3, :3].T + a[:3, 3]
    centre = a[:3, :3] @ (np.array(SHAPE) / 2.0) + a[:3, 3]
    offset = np.array([6.0, 0.0, 0.0])
    first, second = centre - offset, centre + offset
    labels = np.zeros(SHAPE, dtype=np.int16)
    labels[(((world - first) / SEMI_AXES) ** 2).sum(axis=-1) <= 1] = 1
    labels[(((world - second) / SEMI_AXES) ** 2).sum(axis=-1) <= 1] = 2
    return labels, first, second


@pytest.fixture(scope="module")
def nifti(tmp_path_factory):
    labels, first, second = ellipsoids()
    path = tmp_path_factory.mktemp("nifti") / "hand.nii.gz"
    nibabel.save(nibabel.Nifti1Image(labels, affine()), path)
    (path.parent / "hand.labels.json").write_text(json.dumps({"1": "Lunate", "2": "os capitatum"}))
    return path, first, second


def check_ellipsoids(anatomy, first, second):
    assert anatomy.names == ("lunate", "capitate")
    for name, centre in (("lunate", first), ("capitate", second)):
        bone = anatomy.bone(name)
        assert bone.mesh.is_volume
        # Voxels of 0.5 to 0.8 mm: the volume to 3 %, the centroid to a tenth of a voxel.
        assert bone.volume == pytest.approx(VOLUME, rel=0.03)
        np.testing.assert_allclose(bone.landmarks.centroid, centre, atol=0.05)
        # The long axis of inertia is the world x axis (the 6 mm semi-axis).
        assert abs(bone.landmarks.inertia_axes[0] @ [1.0, 0, 0]) > 0.999
        assert bone.mesh.edges_unique_length.mean() == pytest.approx(0.8, rel=0.2)
    joint = anatomy.joint("lunate", "capitate")
    assert joint.min_gap < 0.5  # the ellipsoids touch


def test_a_nifti_label_map_with_a_sidecar_table(nifti, registry):
    path, first, second = nifti
    anatomy = load_anatomy(path, registry, side="right")
    check_ellipsoids(anatomy, first, second)
    assert anatomy.metadata["importer"] == "label-map"
    np.testing.assert_allclose(anatomy.metadata["voxel_spacing"], SPACING)


def test_an_nrrd_in_lps_space_comes_back_in_ras(tmp_path, registry):
    labels, first, second = ellipsoids()
    a = np.diag([-1.0, -1.0, 1.0, 1.0]) @ affine()  # the same voxels, in LPS coordinates
    header = {
        "space": "left-posterior-superior",
        "space directions": a[:3, :3].T,
        "space origin": a[:3, 3],
    }
    path = tmp_path / "hand.nrrd"
    nrrd.write(str(path), labels, header)
    table = tmp_path / "labels.txt"
    table.write_text(
        '# ITK-SNAP label description\n0 0 0 0 0 0 0 "Clear Label"\n'
        '1 255 0 0 1 1 1 "lunate"\n2 0 255 0 1 1 1 "capitate"\n'
    )
    anatomy = load_anatomy(path, registry, labels=table, side="right")
    check_ellipsoids(anatomy, first, second)


def test_label_tables(tmp_path):
    text = tmp_path / "t.txt"
    text.write_text("1 radius\n2 third_metacarpal  # a comment\n\n")
    assert read_label_table(text) == {1: "radius", 2: "third_metacarpal"}
    text.write_text("one radius\n")
    with pytest.raises(InputError, match="line 1: expected 'VALUE NAME'"):
        read_label_table(text)


def test_labels_outside_the_table_and_names_that_are_no_bone_are_reported(
    nifti, tmp_path, registry
):
    path, _, _ = nifti
    anatomy = load_anatomy(path, registry, labels={1: "lunate", 3: "tendon"}, side="right")
    assert anatomy.names == ("lunate",)
    messages = [n.message for n in anatomy.log]
    assert any("label 3 ('tendon') names no bone" in m for m in messages)
    assert any("label 2 is in the image but not in the table" in m for m in messages)


def test_no_table_and_non_integer_labels_are_refused(tmp_path, registry):
    labels, _, _ = ellipsoids()
    path = tmp_path / "bare.nii"
    nibabel.save(nibabel.Nifti1Image(labels, affine()), path)
    with pytest.raises(InputError, match="give the label table"):
        load_anatomy(path, registry)
    fractional = tmp_path / "fractional.nii"
    nibabel.save(nibabel.Nifti1Image(labels.astype(np.float32) * 0.5, affine()), fractional)
    with pytest.raises(AnatomyError, match="not integer labels"):
        load_anatomy(fractional, registry, labels={1: "lunate"})
