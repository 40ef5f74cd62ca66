"""The renderer: views oriented as a surgeon sees them, pictures written off-screen."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from matplotlib.image import imread

from vsurgery.anatomy import AnatomicalFrame
from vsurgery.report.render import Part, render_views, view_axes, visible_labels

RIGHT = AnatomicalFrame(
    origin=[0, 0, 0], distal=[0, -1, 0], radial=[1, 0, 0], dorsal=[0, 0, 1], side="right"
)
LEFT = AnatomicalFrame(
    origin=[0, 0, 0], distal=[0, -1, 0], radial=[-1, 0, 0], dorsal=[0, 0, 1], side="left"
)


@pytest.mark.parametrize(
    ("frame", "view", "thumb_on_the_right"),
    [
        (RIGHT, "dorsal", False),  # the back of a right hand, fingers up: thumb on the left
        (RIGHT, "palmar", True),
        (LEFT, "dorsal", True),
        (LEFT, "palmar", False),
    ],
)
def test_views_put_the_thumb_where_a_surgeon_sees_it(frame, view, thumb_on_the_right):
    right, up, toward = view_axes(frame, view)
    np.testing.assert_allclose(up, frame.distal)
    assert (right @ frame.radial > 0) == thumb_on_the_right
    np.testing.assert_allclose(np.cross(right, up), toward, atol=1e-12)  # a proper screen


def test_a_picture_shows_its_parts(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    box = trimesh.creation.box(extents=[4, 4, 4]).apply_translation([12, 0, 0])
    parts = [Part(sphere, (0.9, 0.2, 0.2), "ball"), Part(box, (0.2, 0.2, 0.9), "box")]
    path = render_views(parts, RIGHT, tmp_path / "out" / "parts.png", title="test")
    image = imread(path)[..., :3]
    reddish = (image[..., 0] > image[..., 2] + 0.2).sum()
    bluish = (image[..., 2] > image[..., 0] + 0.2).sum()
    # Seen from three sides, the ball's silhouette (a 5 mm disc) outweighs the box's (4 mm square).
    assert reddish > bluish > 0
    assert not list((tmp_path / "out").glob(".*"))  # no temporary file left behind


def test_only_the_parts_seen_are_labelled():
    # A 5 mm ball with a 3 mm ball hidden behind it seen from dorsal (+z), and beside it
    # from radial (+x): the hidden one is labelled only where it is seen.
    front = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    hidden = trimesh.creation.icosphere(subdivisions=3, radius=3.0).apply_translation([0, 0, -9])
    parts = [Part(front, label="front"), Part(hidden, label="hidden")]
    assert [label for label, _, _ in visible_labels(parts, RIGHT, "dorsal")] == ["front"]
    radial = visible_labels(parts, RIGHT, "radial")
    assert [label for label, _, _ in radial] == ["front", "hidden"]
    # Each label sits on its own part's picture: screen x (right) of the radial view of a
    # right wrist is dorsal, so the front ball is labelled about 9 mm from the hidden one.
    (_, x_front, _), (_, x_hidden, _) = radial
    assert abs(abs(x_front - x_hidden) - 9.0) < 1.5


def test_see_through_and_outlined_parts_hide_nothing(tmp_path):
    # A ball behind a see-through veil and an outlined box, seen from dorsal (+z).
    ball = trimesh.creation.icosphere(subdivisions=3, radius=3.0)
    # Faces of 0.5 mm or less: a part is seen where its face centres fall.
    veil = trimesh.creation.box(extents=[12, 12, 1]).apply_translation([0, 0, 5])
    veil = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(veil.vertices, veil.faces, 0.5))
    ghost = trimesh.creation.box(extents=[10, 10, 10]).apply_translation([0, 0, 10])
    ghost = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(ghost.vertices, ghost.faces, 0.5))
    parts = [
        Part(ball, (0.9, 0.2, 0.2), "ball"),
        Part(veil, (0.2, 0.2, 0.9), "veil", alpha=0.3),
        Part(ghost, (0.2, 0.7, 0.2), "ghost", outline=True),
    ]
    assert [label for label, _, _ in visible_labels(parts, RIGHT, "dorsal")] == [
        "ball",
        "veil",
        "ghost",
    ]
    path = render_views(
        parts,
        RIGHT,
        tmp_path / "veiled.png",
        views=("dorsal",),
        legend=[("ball", (0.9, 0.2, 0.2))],
    )
    image = imread(path)[..., :3]
    # The ball shows through the veil (red over blue), the ghost is a line, not a face:
    # far fewer green pixels than the 10 mm square it stands for.
    reddish = (image[..., 0] > image[..., 2] + 0.15) & (image[..., 0] > image[..., 1] + 0.15)
    greenish = (image[..., 1] > image[..., 0] + 0.2) & (image[..., 1] > image[..., 2] + 0.2)
    assert reddish.sum() > 500
    assert 0 < greenish.sum() < 0.2 * reddish.sum() * (10 * 10) / (np.pi * 3**2)


def test_an_outline_is_the_shadow_of_the_solid():
    from vsurgery.report.render import outline

    box = trimesh.creation.box(extents=[4, 6, 8])
    right, up, _ = view_axes(RIGHT, "dorsal")
    [loop] = outline(box, right, up)
    # Seen from dorsal (+z) the box's shadow is its 4 x 6 mm face, closed.
    closed = np.vstack([loop, loop[:1]])
    x, y = closed[:, 0], closed[:, 1]
    area = 0.5 * abs(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))
    assert area == pytest.approx(24.0, rel=1e-9)
    np.testing.assert_allclose(loop[0], loop[-1])


def test_a_title_the_font_cannot_draw_is_drawn_with_question_marks(tmp_path, caplog):
    # A plan's name in Japanese: matplotlib warned once per glyph (warnings are errors in
    # the tests); the picture says '?' and the log says which characters.
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=5.0)
    path = render_views(
        [Part(sphere, (0.9, 0.9, 0.8))], RIGHT, tmp_path / "fca.png", title="FCA 手関節 é"
    )
    assert path.read_bytes()[:4] == b"\x89PNG"
    [record] = caplog.records
    assert record.getMessage() == "fca.png: the font has no '手', '節', '関'; drawn as '?'"
