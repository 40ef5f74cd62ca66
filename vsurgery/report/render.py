"""Draw closed surfaces from the anatomical views (dorsal, radial, palmar), off-screen.

Any set of parts (bones, cartilage layers, a plate, screws) renders from the views of one
`AnatomicalFrame`, fingers up: each view is an orthographic projection onto the plane
facing that direction, drawn far to near (painter's order) with back faces culled and a
light from the viewer, through matplotlib's Agg back end (no display needed)::

    parts = [Part(b.mesh, bone_colour(anatomy.region, b.name), b.name) for b in anatomy]
    render_views(parts, anatomy.frame, "wrist.png", title="shipped wrist")

A part's `face_colours` (m, 3) colours face by face (a joint surface, a stress map); its
`alpha` below 1 draws it see-through (subdued cartilage), `outline` as its dashed
silhouette over the rest (what an excision took, where it was). A `legend` of (text,
colour) pairs goes under the views.
"""

from __future__ import annotations

import functools
import io
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from vsurgery.anatomy.frame import AnatomicalFrame
from vsurgery.io import atomic_write_bytes
from vsurgery.plugins.types import Region

Colour = tuple[float, float, float]

#: The views: name, the direction the viewer looks from.
VIEWS: dict[str, str] = {
    "dorsal": "dorsal",
    "radial": "radial",
    "palmar": "palmar",
    "ulnar": "ulnar",
    "distal": "distal",  # end-on, onto the articular surface of the radius; dorsal up
    "proximal": "proximal",
}

#: Colours of construct parts, for the surgery's pictures: the implants cool and dark
#: against the bones' warm and pale hues, the cartilage a pale grey-blue no bone shares.
PART_COLOURS: dict[str, Colour] = {
    "cartilage": (0.70, 0.80, 0.90),
    "plate": (0.20, 0.32, 0.55),
    "screw": (0.10, 0.55, 0.60),
    "excised": (0.55, 0.55, 0.58),
    "bone": (0.88, 0.86, 0.78),
}


def bone_colour(region: Region | None, bone: str) -> Colour:
    """Return `bone`'s colour in `region`'s pictures (`Region.colours`), else bone-ivory."""
    colours = {} if region is None else region.colours
    return colours.get(bone, PART_COLOURS["bone"])


@dataclass(frozen=True, eq=False)
class Part:
    """One surface to draw: `mesh` (closed, outward, mm), `colour` (r, g, b in 0..1), an
    optional `label` written at its centre, optional `face_colours` (m, 3) overriding
    `colour` face by face, its opacity `alpha` (1: opaque; a see-through part hides
    nothing behind it), and `outline`: drawn as its dashed silhouette only, over the
    other parts (it hides nothing either)."""

    mesh: trimesh.Trimesh
    colour: Colour = (0.85, 0.82, 0.74)
    label: str = ""
    face_colours: np.ndarray | None = None
    alpha: float = 1.0
    outline: bool = False

    @property
    def opaque(self) -> bool:
        """Whether it hides what lies behind it."""
        return self.alpha >= 1.0 and not self.outline


def view_axes(frame: AnatomicalFrame, view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (right, up, toward the viewer) unit vectors of the screen for `view`.

    Up is distal (fingers up); the viewer looks from the named side, so the dorsal view of
    a right wrist has its thumb on the left, as a surgeon sees the back of the hand. The
    end-on views (distal, proximal) have dorsal up.
    """
    toward = frame.axis(VIEWS[view])
    up = frame.dorsal if view in ("distal", "proximal") else frame.distal
    return np.cross(up, toward), up, toward


def visible_labels(
    parts: Sequence[Part], frame: AnatomicalFrame, view: str, min_area: float = 12.0
) -> list[tuple[str, float, float]]:
    """Return (label, x, y) screen positions, mm, of the labelled parts that can be seen
    in `view`: over at least `min_area` mm^2 of the picture, no other part is in front.

    Each part is labelled at the point of its seen region nearest that region's centre
    (inside it, even where the region is not convex). Which part is seen where is read on
    a 1 mm grid of the picture from the nearest front-facing face of an opaque part: a
    label drawn over a bone hidden behind another would name the wrong one. A see-through
    part is seen wherever it is drawn.
    """
    right, up, toward = view_axes(frame, view)
    centres, depths, owners = [], [], []
    for index, part in enumerate(parts):
        front = np.asarray(part.mesh.face_normals) @ toward > 0
        centre = np.asarray(part.mesh.triangles_center)[front]
        centres.append(np.column_stack([centre @ right, centre @ up]))
        depths.append(centre @ toward)
        owners.append(np.full(len(centre), index))
    xy, depth, owner = np.concatenate(centres), np.concatenate(depths), np.concatenate(owners)
    if not len(xy):
        return []
    cell = np.floor(xy - xy.min(axis=0)).astype(np.int64)
    key = cell[:, 0] * (cell[:, 1].max() + 1) + cell[:, 1]
    opaque = np.array([part.opaque for part in parts])[owner]
    # The nearest opaque face in each cell is seen; a see-through part, in every cell it
    # covers (one face a cell).
    order = np.flatnonzero(opaque)[np.lexsort((-depth[opaque], key[opaque]))]
    seen = order[np.r_[True, key[order][1:] != key[order][:-1]]] if len(order) else order
    through = np.flatnonzero(~opaque)
    cells = owner[through] * (key.max() + 1) + key[through]
    through = through[np.unique(cells, return_index=True)[1]]
    seen = np.concatenate([seen, through])
    labels = []
    for index, part in enumerate(parts):
        mine = seen[owner[seen] == index]
        if not part.label or len(mine) < min_area:  # one cell is 1 mm^2
            continue
        spot = xy[mine]
        x, y = spot[np.argmin(np.linalg.norm(spot - spot.mean(axis=0), axis=1))]
        labels.append((part.label, float(x), float(y)))
    return labels


def _draw_view(axes, parts: Sequence[Part], frame: AnatomicalFrame, view: str) -> None:
    from matplotlib.collections import LineCollection, PolyCollection

    right, up, toward = view_axes(frame, view)
    polygons, colours, depths = [], [], []
    for part in parts:
        if part.outline:
            continue
        mesh = part.mesh
        normals = np.asarray(mesh.face_normals)
        front = normals @ toward > 0  # closed surfaces: back faces are hidden anyway
        triangles = np.asarray(mesh.triangles)[front]
        polygons.append(np.stack([triangles @ right, triangles @ up], axis=-1))
        depths.append(triangles.mean(axis=1) @ toward)
        base = (
            np.broadcast_to(np.asarray(part.colour), (len(mesh.faces), 3))
            if part.face_colours is None
            else np.asarray(part.face_colours)
        )[front]
        # Light from the viewer and a little from above: a dull matte bone.
        light = trimesh.unitize(toward + 0.35 * up)
        shade = 0.35 + 0.65 * np.clip(normals[front] @ light, 0.0, 1.0)
        rgb = np.clip(base * shade[:, None], 0.0, 1.0)
        colours.append(np.column_stack([rgb, np.full(len(rgb), part.alpha)]))
    polygon = np.concatenate(polygons)
    colour = np.concatenate(colours)
    order = np.argsort(np.concatenate(depths))  # far first
    # The edges close the hairline gaps between opaque faces; a see-through face has none
    # (its edges would draw its mesh).
    edges = colour.copy()
    edges[edges[:, 3] < 1.0, 3] = 0.0
    axes.add_collection(
        PolyCollection(
            polygon[order], facecolors=colour[order], edgecolors=edges[order], linewidths=0.2
        )
    )
    for part in parts:
        if part.outline:
            loops = outline(part.mesh, right, up)
            axes.add_collection(
                LineCollection(loops, colors=[part.colour], linewidths=1.0, linestyles="--")
            )
    for label, x, y in _spread(visible_labels(parts, frame, view)):
        axes.text(
            x,
            y,
            label,
            fontsize=6,
            ha="center",
            va="center",
            bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.7, "lw": 0},
        )
    corners = polygon.reshape(-1, 2)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    margin = 0.04 * (hi - lo).max()
    axes.set_xlim(lo[0] - margin, hi[0] + margin)
    axes.set_ylim(lo[1] - margin, hi[1] + margin)
    axes.set_aspect("equal")
    axes.set_xticks([])
    axes.set_yticks([])


def outline(mesh: trimesh.Trimesh, right: np.ndarray, up: np.ndarray) -> list[np.ndarray]:
    """Return the outline of a closed `mesh` seen with screen axes `right` and `up`: the
    loops (k, 2) mm of its shadow on the screen (manifold3d's projection), holes included."""
    from vsurgery.geometry.boolean import to_manifold

    turn = np.eye(4)
    turn[:3, :3] = np.stack([right, up, np.cross(right, up)])
    shadow = to_manifold(mesh.copy().apply_transform(turn), "outline").project()
    return [np.vstack([loop, loop[:1]]) for loop in map(np.asarray, shadow.to_polygons())]


#: A label's box on the picture, mm per character and in height (6 pt text at the views'
#: scale of about 3.5 pt a millimetre).
LABEL_CHAR_MM, LABEL_HEIGHT_MM = 1.0, 2.4


def drawable(text: str, picture: str | Path) -> str:
    """Return `text` (a plan's name, a folder's) with each character that the picture's
    font cannot draw replaced by '?', saying which in the log once, rather than
    matplotlib's warning per glyph."""
    charmap = _font_characters()
    missing = sorted({c for c in text if ord(c) not in charmap and not c.isspace()})
    if not missing:
        return text
    logging.getLogger("vsurgery").warning(
        "%s: the font has no %s; drawn as '?'", Path(picture).name, ", ".join(map(repr, missing))
    )
    return "".join("?" if c in missing else c for c in text)


@functools.cache
def _font_characters() -> frozenset[int]:
    from matplotlib import font_manager, ft2font

    font = ft2font.FT2Font(font_manager.findfont(font_manager.FontProperties()))
    return frozenset(font.get_charmap())


def _spread(labels: list[tuple[str, float, float]]) -> list[tuple[str, float, float]]:
    """Return `labels` moved up or down, by whole label heights, off the ones placed
    before them that they would overlap."""
    placed: list[tuple[str, float, float]] = []
    for text, x, y in labels:
        for shift in (0.0, -1.0, 1.0, -2.0, 2.0):
            ty = y + shift * LABEL_HEIGHT_MM
            if all(
                abs(x - px) > 0.5 * LABEL_CHAR_MM * (len(text) + len(pt))
                or abs(ty - py) > LABEL_HEIGHT_MM
                for pt, px, py in placed
            ):
                break
        placed.append((text, x, ty))
    return placed


def render_views(
    parts: Sequence[Part],
    frame: AnatomicalFrame,
    path: str | Path,
    views: Sequence[str] = ("dorsal", "radial", "palmar"),
    title: str = "",
    dpi: int = 150,
    legend: Sequence[tuple[str, Colour]] = (),
    extra: Sequence[tuple[str, str, Sequence[Part]]] = (),
) -> Path:
    """Write a PNG of `parts` seen from each of `views` side by side to `path`; return it.

    `extra` panels follow, each (title, view, its own parts): the same construct drawn
    another way (bones see-through to show the screws in them). A 10 mm scale bar sits in
    the corner of the first view and of each extra panel; `legend` (text, colour) pairs go
    in a row under the views.
    Nothing opens a window.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    panels = [(f"{view} view", view, parts) for view in views] + list(extra)
    figure = Figure(figsize=(3.4 * len(panels), 5.2), dpi=dpi)
    FigureCanvasAgg(figure)
    for index, (heading, view, shown) in enumerate(panels):
        axes = figure.add_subplot(1, len(panels), index + 1)
        _draw_view(axes, shown, frame, view)
        axes.set_title(heading, fontsize=9)
        if index == 0 or index >= len(views):  # an extra panel has a scale of its own
            x0, _ = axes.get_xlim()
            y0, _ = axes.get_ylim()
            axes.plot([x0 + 2, x0 + 12], [y0 + 2, y0 + 2], color="black", linewidth=2)
            axes.text(x0 + 7, y0 + 3, "10 mm", fontsize=6, ha="center", va="bottom")
    if title:
        figure.suptitle(drawable(title, path), fontsize=10)
    if legend:
        from matplotlib.patches import Patch

        handles = [
            Patch(facecolor=colour, edgecolor="none", label=drawable(text, path))
            for text, colour in legend
        ]
        figure.legend(
            handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False
        )
    figure.tight_layout(rect=(0.0, 0.06 if legend else 0.0, 1.0, 1.0))
    # Through a temporary file and a rename: a failed drawing leaves no half-written PNG.
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return atomic_write_bytes(path, buffer.getvalue())
