"""Write the bad-input files of the import checks (run from anywhere; the files are
committed, this says how they were made). Spheres of 5 mm radius, 320 faces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).parent


def sphere(radius: float = 5.0, centre=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=2, radius=radius).apply_translation(centre)


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def voxel_ring(size: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """Return (vertices, faces) of the blocky surface of seven voxels in a ring, two of
    which touch along one edge only, as a voxel export of one bone can: one piece whose
    edge there is shared by four faces (not manifold)."""
    cells = {(0, 0), (0, -1), (1, -1), (2, -1), (2, 0), (2, 1), (1, 1)}
    corners, faces = {}, []

    def corner(x: int, y: int, z: int) -> int:
        return corners.setdefault((x, y, z), len(corners))

    for x, y in sorted(cells):
        # Each side of the voxel facing an empty cell (and its top and bottom) is a quad,
        # wound counter-clockwise seen from outside.
        sides = [((x + 1, y), [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)])]
        sides.append(((x - 1, y), [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)]))
        sides.append(((x, y + 1), [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)]))
        sides.append(((x, y - 1), [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)]))
        sides.append((None, [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]))
        sides.append((None, [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)]))
        for neighbour, quad in sides:
            if neighbour in cells:
                continue
            a, b, c, d = (corner(x + i, y + j, k) for i, j, k in quad)
            faces += [(a, b, c), (a, c, d)]
    vertices = np.array(sorted(corners, key=corners.get), dtype=np.float64) * size
    return vertices, np.array(faces)


def main() -> None:
    (HERE / "empty.stl").write_bytes(b"")
    (HERE / "garbage.stl").write_text("this is not a surface file\n" * 3)
    s = sphere()
    nan = s.vertices.copy()
    nan[7] = [np.nan, 0.0, 1.0]
    write_obj(HERE / "nan.obj", nan, s.faces)
    # A cap of the sphere cut off: a hole whose rim is about 2 pi 4 mm = 25 mm.
    keep = s.triangles_center[:, 2] < 3.0
    s.submesh([np.flatnonzero(keep)], append=True).export(HERE / "open_large.off")
    # One vertex's fan removed: a hole with a rim of about 5 mm.
    fan = np.any(s.faces == 0, axis=1)
    s.submesh([np.flatnonzero(~fan)], append=True).export(HERE / "open_small.off")
    trimesh.Trimesh(s.vertices, s.faces[:, ::-1], process=False).export(HERE / "inverted.off")
    degenerate = np.vstack([s.faces, [[0, 0, 1], [3, 4, 4]], s.faces[:2]])
    write_obj(HERE / "degenerate.obj", s.vertices, degenerate)
    # A fin: a third face on an existing edge, to a new vertex (dropped as a loose piece).
    a, b = s.faces[0][:2]
    fin_vertices = np.vstack([s.vertices, [[0.0, 0.0, 9.0]]])
    write_obj(HERE / "fin.obj", fin_vertices, np.vstack([s.faces, [[a, b, len(s.vertices)]]]))
    write_obj(HERE / "nonmanifold.obj", *voxel_ring())
    sphere(0.005).export(HERE / "metres.stl")  # a 5 mm sphere written in metres
    # A binary STL cut off in its 101st triangle (an interrupted copy).
    (HERE / "truncated.stl").write_bytes(sphere().export(file_type="stl")[: 84 + 50 * 100 + 17])
    two = trimesh.util.concatenate([sphere(), sphere(centre=(20.0, 0.0, 0.0))])
    two.export(HERE / "pieces.off")
    for folder, files in {
        "duplicate": {"lunate.off": sphere(), "Lunate_R.off": sphere(centre=(12, 0, 0))},
        "overlap": {"lunate.off": sphere(), "capitate.off": sphere(centre=(8.0, 0, 0))},
    }.items():
        (HERE / folder).mkdir(exist_ok=True)
        for name, mesh in files.items():
            mesh.export(HERE / folder / name)


if __name__ == "__main__":
    main()
