"""The import checks, one bad input file per case (tests/data/bad, made by
make_bad_inputs.py): each is refused with a message naming it, or repaired with a note."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from vsurgery.anatomy.checks import ImportSettings, check_surface
from vsurgery.anatomy.load import load_anatomy
from vsurgery.anatomy.surface_folder import read_surface
from vsurgery.errors import AnatomyError, InputError

BAD = Path(__file__).parent / "data" / "bad"
SPHERE_VOLUME = 4 / 3 * np.pi * 5.0**3  # the files' 5 mm spheres (faceted: 3% less)


@pytest.fixture
def registry(installed_registry):
    """The wrist installed: the built-in importers name the bones as its region does
    (``Lunate_R``, ``os_capitatum``, ``MC3``) and order them proximal to distal."""
    return installed_registry


def checked(file: str, **settings):
    path = BAD / file
    return check_surface("lunate", read_surface(path), str(path), ImportSettings(**settings))


@pytest.mark.parametrize(
    ("file", "message"),
    [
        ("empty.stl", "the file is empty"),
        ("garbage.stl", "garbage.stl"),
        ("truncated.stl", "header declares 320 triangles .* holds 5101 bytes .* truncated"),
        ("nan.obj", r"vertex 7 \(counted from 0, in the file's order\) is at \(nan, 0, 1\)"),
        ("open_large.off", "the surface is open: 1 hole"),
        ("metres.stl", "looks like metres: give --units m"),
        ("pieces.off", "several large pieces"),
        # Seven 4 mm voxels in a ring, two touching along the edge x = y = 4 mm only.
        ("nonmanifold.obj", r"not manifold: 1 edge\(s\) .* the first at \(4\.0, 4\.0, 2\.0\) mm"),
    ],
)
def test_bad_inputs_are_refused_saying_what_and_where(file, message):
    with pytest.raises(AnatomyError, match=message) as caught:
        checked(file)
    assert file in str(caught.value)


@pytest.mark.parametrize(
    ("file", "note"),
    [
        ("open_small.off", "closed 1 hole"),
        ("inverted.off", "wound inward"),
        ("degenerate.obj", "removed 2 degenerate and 2 repeated face"),
        # A fin on an edge of the sphere (three faces on one edge) hangs off the surface.
        ("fin.obj", "dropped 1 loose piece(s) of 1 face"),
    ],
)
def test_repairable_inputs_are_repaired_with_a_note(file, note):
    mesh, notes = checked(file)
    assert mesh.is_volume
    assert mesh.volume == pytest.approx(SPHERE_VOLUME, rel=0.05)
    assert any(note in n.message and n.kind == "repair" for n in notes), notes


def test_metres_are_converted_when_the_user_says_so():
    mesh, notes = checked("metres.stl", units="m")
    assert mesh.volume == pytest.approx(SPHERE_VOLUME, rel=0.05)
    assert any("converted from metres" in n.message for n in notes)


def test_units_must_be_mm_or_m():
    with pytest.raises(InputError, match="units 'cm'"):
        ImportSettings(units="cm")


def test_two_files_for_one_bone_are_refused(registry):
    with pytest.raises(
        AnatomyError, match=r"more than one file for a bone \(lunate: Lunate_R\.off, lunate\.off\)"
    ):
        load_anatomy(BAD / "duplicate", registry)


def test_overlapping_bones_are_refused_beyond_the_tolerance(registry):
    # Two 5 mm spheres 8 mm apart overlap by 2 mm.
    with pytest.raises(
        AnatomyError, match=r"capitate and lunate by 1\.9\d mm|lunate and capitate by 1\.9\d mm"
    ):
        load_anatomy(BAD / "overlap", registry, side="right")
    anatomy = load_anatomy(
        BAD / "overlap", registry, side="right", checks=ImportSettings(max_overlap_mm=3.0)
    )
    assert any(n.kind == "warning" and "overlaps" in n.message for n in anatomy.log)


def test_a_folder_names_its_bones_and_reports_the_rest(tmp_path, registry):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    sphere.export(tmp_path / "Os_Lunatum.stl")
    sphere.copy().apply_translation([11, 0, 0]).export(tmp_path / "capitate_R.ply")
    sphere.copy().apply_translation([0, 30, 0]).export(tmp_path / "skin.obj")
    sphere.copy().apply_translation([30, 0, 0]).export(tmp_path / "seg_07.off")
    (tmp_path / "mapping.json").write_text('{"seg_07.off": "third metacarpal"}')
    anatomy = load_anatomy(tmp_path, registry, side="right")
    assert anatomy.names == ("lunate", "capitate", "mc3")
    assert anatomy.metadata["files"] == {
        "lunate": "Os_Lunatum.stl",
        "capitate": "capitate_R.ply",
        "mc3": "seg_07.off",
    }
    assert any("skin.obj names no bone" in n.message for n in anatomy.log)
    assert anatomy.joint("lunate", "capitate").min_gap == pytest.approx(1.0, abs=0.1)
    np.testing.assert_allclose(anatomy.bone("mc3").landmarks.centroid, [30, 0, 0], atol=1e-6)


def test_a_bad_mapping_names_the_file(tmp_path, registry):
    shutil.copy(BAD / "inverted.off", tmp_path / "a.off")
    (tmp_path / "mapping.json").write_text('{"a.off": "kneecap"}')
    with pytest.raises(InputError, match=r"'kneecap' \(for a\.off\) is not a bone"):
        load_anatomy(tmp_path, registry)


def test_missing_bones_are_named(tmp_path, registry):
    trimesh.creation.icosphere(radius=5.0).export(tmp_path / "lunate.stl")
    with pytest.raises(AnatomyError, match="bones missing for what was asked: scaphoid, capitate"):
        load_anatomy(tmp_path, registry, require=["scaphoid", "capitate"])
