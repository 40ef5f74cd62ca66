"""The report's von Mises maps: views from the anatomy's dorsal and radial sides, never a
mirror image, drawn from a run's implant surface."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.report.figures import VIEWS, _directions, _maps, projected

# A right wrist's frame (rows distal, radial, dorsal): distal x radial = dorsal.
RIGHT = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def plate() -> trimesh.Trimesh:
    """A 20 mm (distal) x 10 mm (radial) x 1.5 mm (dorsal) plate in the right frame."""
    box = trimesh.creation.box(extents=[10.0, 20.0, 1.5])  # x radial, y distal, z palmar
    return box.apply_translation([5.0, 10.0, -0.75])


def test_seen_from_dorsal_the_plate_shows_its_face_and_from_radial_its_edge():
    points = plate().vertices
    directions = _directions(RIGHT)
    (_, (up, toward)), (_, (up2, toward2)) = VIEWS
    face, depth, across = projected(points, directions, up, toward)
    assert np.ptp(face, axis=0) == pytest.approx([10.0, 20.0])
    assert np.ptp(depth) == pytest.approx(1.5)
    # Looking down on the back of a right hand, distal up, the ulnar side is on the right.
    assert across == "ulnar"
    radial_most = points @ RIGHT[1] == (points @ RIGHT[1]).max()
    assert (face[radial_most, 0] < face[~radial_most, 0].min() + 1e-9).all()
    edge, depth2, across2 = projected(points, directions, up2, toward2)
    assert np.ptp(edge, axis=0) == pytest.approx([1.5, 20.0])
    assert across2 == "dorsal" and np.ptp(depth2) == pytest.approx(10.0)
    # A left hand (radial the other way) is drawn as seen, not as the right one mirrored.
    left = _directions(RIGHT * np.array([[1.0], [-1.0], [1.0]]))
    assert projected(points, left, up, toward)[2] == "radial"


def test_the_maps_are_drawn_from_a_runs_implant_surface(tmp_path):
    mesh = plate()
    stress = mesh.vertices[:, 1] * 5.0  # 0 to 100 MPa along the plate
    folder = tmp_path / "runs" / "x"
    folder.mkdir(parents=True)
    np.savez_compressed(
        folder / "implant.npz",
        points=mesh.vertices,
        triangles=mesh.faces,
        von_mises=stress,
        part=np.zeros(len(mesh.faces), int),
        parts=np.array(["plate"]),
        frame=RIGHT,
    )
    run = {
        "status": "solved",
        "construct": "dorsal-spider",
        "load_case": "max-grip",
        "variation": "baseline",
        "metrics": {"implant": {"peak_von_mises_MPa": {"raw": 100.0, "filtered": 100.0}}},
        "files": {"implant.npz": "runs/x/implant.npz"},
    }
    (tmp_path / "figures").mkdir()
    drawn = _maps({"runs": [run]}, tmp_path, tmp_path / "figures")
    path = drawn["von-mises-dorsal-spider-max-grip"]
    import matplotlib.image

    image = matplotlib.image.imread(path)
    # The inferno colours of the stress fill part of the picture (not a blank figure).
    coloured = (image[..., :3].max(axis=-1) - image[..., :3].min(axis=-1)) > 0.3
    assert 0.02 < coloured.mean() < 0.6
