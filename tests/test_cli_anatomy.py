"""``vsurgery anatomy import`` and ``show``, run in-process as a user would run them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from vsurgery.cli import main

BAD = Path(__file__).parent / "data" / "bad"


@pytest.fixture
def registry(installed_registry):
    """The wrist installed: the built-in importers name the bones as its region does
    (``Lunate_R``, ``os_capitatum``, ``MC3``) and order them proximal to distal."""
    return installed_registry


@pytest.fixture
def folder(tmp_path) -> Path:
    """A lunate and a capitate 1 mm apart, and a trapezium, as STL files."""
    source = tmp_path / "bones"
    source.mkdir()
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    sphere.export(source / "lunate.stl")
    sphere.copy().apply_translation([11, 0, 0]).export(source / "capitate.stl")
    sphere.copy().apply_translation([11, 12, 0]).export(source / "trapezium.stl")
    return source


def test_import_writes_one_stl_per_bone_and_anatomy_json(folder, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["anatomy", "import", str(folder), "--out", str(out), "--side", "right"]) == 0
    assert "wrote 3 bones" in capsys.readouterr().out
    record = json.loads((out / "anatomy.json").read_text())
    assert sorted(record["bones"]) == ["capitate", "lunate", "trapezium"]
    joint = next(j for j in record["joints"] if j["name"] == "lunate-capitate")
    assert joint["kind"] == "midcarpal" and joint["min_gap_mm"] == pytest.approx(1.0, abs=0.1)
    faces = joint["surfaces"]["lunate"]["faces"]
    assert len(faces) == len(joint["surfaces"]["lunate"]["gap_mm"]) > 10
    lunate = trimesh.load_mesh(out / "lunate.stl")
    assert lunate.is_volume
    np.testing.assert_allclose(record["bones"]["lunate"]["centroid"], [0, 0, 0], atol=1e-6)
    assert record["frame"]["side"] == "right"
    # What was written reads back through the folder importer.
    assert main(["anatomy", "show", str(out), "--png", str(tmp_path / "again.png")]) == 0


def test_show_prints_the_table_and_draws_three_views(folder, tmp_path, capsys):
    png = tmp_path / "bones.png"
    assert main(["anatomy", "show", str(folder), "--png", str(png)]) == 0
    printed = capsys.readouterr().out
    assert "lunate" in printed and "capitate 1.0" in printed and "yes" in printed
    from matplotlib.image import imread

    image = imread(png)
    assert image.shape[1] > 1.5 * image.shape[0]  # three views side by side
    assert image[..., :3].std() > 0.05  # not blank


def test_a_bad_input_is_one_line_and_exit_status_2(tmp_path, capsys):
    source = tmp_path / "bad"
    source.mkdir()
    (source / "lunate.stl").write_bytes((BAD / "empty.stl").read_bytes())
    assert main(["anatomy", "import", str(source), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.startswith("vsurgery: error: ") and "the file is empty" in error
    assert len(error.strip().splitlines()) <= 2
    assert not (tmp_path / "out").exists()


def test_units_option_converts_metres(tmp_path, capsys):
    source = tmp_path / "m"
    source.mkdir()
    (source / "lunate.stl").write_bytes((BAD / "metres.stl").read_bytes())
    assert main(["anatomy", "import", str(source), "--out", str(tmp_path / "o")]) == 2
    assert "--units m" in capsys.readouterr().err
    assert (
        main(["anatomy", "import", str(source), "--units", "m", "--out", str(tmp_path / "o")]) == 0
    )


def test_show_the_shipped_wrist(tmp_path, capsys, shipped_wrist):
    png = tmp_path / "wrist.png"
    assert main(["anatomy", "show", "wrist", "--png", str(png)]) == 0
    printed = capsys.readouterr().out
    assert "radius" in printed and "model-derived" not in printed  # the table, not the docs
    assert "scaphoid 1.5" in printed  # radius row: the radiocarpal gap
    assert png.stat().st_size > 50_000


def test_an_exported_wrist_reads_back_with_its_frame_and_provenance(
    tmp_path, shipped_wrist, registry
):
    from vsurgery.anatomy import load_anatomy

    out = tmp_path / "wrist"
    assert main(["anatomy", "import", "wrist", "--out", str(out)]) == 0
    again = load_anatomy(out, registry)
    assert again.names == shipped_wrist.names
    assert (
        again.metadata["model_derived"] is True and again.metadata["importer"] == "surface-folder"
    )
    np.testing.assert_allclose(again.frame.distal, shipped_wrist.frame.distal)
    np.testing.assert_allclose(
        again.bone("radius").landmarks.points["radial_styloid"],
        shipped_wrist.bone("radius").landmarks.points["radial_styloid"],
    )
    for bone in shipped_wrist:
        assert again.bone(bone.name).volume == pytest.approx(bone.volume, rel=1e-6)
    assert [j.name for j in again.joints] == [j.name for j in shipped_wrist.joints]
