"""The study report's figures (PNG, matplotlib's Agg, no display needed).

- ``peaks.png``: the implant's peak von Mises stress (raw and after the artefact filter)
  per construct and load case;
- ``load-shares.png``: each run's load shares beside the literature's;
- ``sensitivity.png``: the filtered peak of each construct across the variations;
- ``von-mises-CONSTRUCT-LOADCASE.png``: the plate and screws coloured by von Mises stress,
  from the dorsal and the radial side, every map of the study on one colour scale.

`draw_figures` draws those the results hold data for and returns their paths by name.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from vsurgery.report.comparison import BASELINE, HEALTHY, peak, solved

#: The views of the von Mises maps: (title, the direction drawn up, the one toward the
#: viewer); the horizontal is up x toward, so that no view is a mirror image, and the
#: surface is drawn back to front. A run cached before its implant.npz held the anatomy's
#: frame is drawn along the global axes.
VIEWS = (("from dorsal", ("distal", "dorsal")), ("from radial", ("distal", "radial")))
GLOBAL_VIEWS = (("along x", ("z", "x")), ("along y", ("z", "y")))
#: The colour map of stress.
STRESS_MAP = "inferno"


def draw_figures(results: Mapping[str, Any], out_dir: Path) -> dict[str, Path]:
    """Draw the figures into ``out_dir/figures`` (kept if already drawn for the same
    results); return {name: path}."""
    import matplotlib

    matplotlib.use("Agg")
    folder = out_dir / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    drawn: dict[str, Path] = {}
    for name, draw in (
        ("peaks", _peaks),
        ("load-shares", _load_shares),
        ("sensitivity", _sensitivity),
    ):
        path = folder / f"{name}.png"
        if path.exists() or draw(results, path):
            drawn[name] = path
    drawn |= _maps(results, out_dir, folder)
    return drawn


def _save(figure, path: Path) -> bool:
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(figure)
    return True


def _peaks(results, path: Path) -> bool:
    import matplotlib.pyplot as plt

    runs = [r for r in solved(results) if peak(r) is not None]
    if not runs:
        return False
    cases = sorted({r["load_case"] for r in runs})
    constructs = sorted({r["construct"] for r in runs})
    figure, axes = plt.subplots(figsize=(6.4, 3.6))
    width = 0.8 / len(constructs)
    for k, construct in enumerate(constructs):
        for which, alpha in (("raw", 0.35), ("filtered", 1.0)):
            values = [
                next(
                    (
                        peak(r, which)
                        for r in runs
                        if r["construct"] == construct and r["load_case"] == c
                    ),
                    0.0,
                )
                for c in cases
            ]
            axes.bar(
                np.arange(len(cases)) + k * width,
                values,
                width * 0.9,
                alpha=alpha,
                color=f"C{k}",
                label=f"{construct} ({which})",
            )
    axes.set_xticks(np.arange(len(cases)) + width * (len(constructs) - 1) / 2, cases)
    axes.set_ylabel("peak von Mises stress (MPa)")
    axes.set_title("Implant peak stress: raw and after the artefact filter")
    axes.legend(fontsize=7)
    return _save(figure, path)


def _load_shares(results, path: Path) -> bool:
    import matplotlib.pyplot as plt

    runs = solved(results)
    groups = sorted({g for r in runs for g in r["metrics"]["load_share"]})
    if not runs or not groups:
        return False
    figure, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.6), squeeze=False)
    for ax, group in zip(axes[0], groups, strict=True):
        labels, bars = [], []
        for r in runs:
            shares = r["metrics"]["load_share"].get(group)
            if shares:
                labels.append(f"{r['construct']}\n{r['load_case']}")
                bars.append(shares)
        literature = next(
            (
                r["metrics"]["load_share_detail"][group]["literature_percent"]
                for r in runs
                if r["metrics"]["load_share_detail"].get(group, {}).get("literature_percent")
            ),
            None,
        )
        if literature:
            labels.append("literature")
            bars.append(literature)
        names = sorted({k for b in bars for k in b})
        bottoms = np.zeros(len(bars))
        for k, name in enumerate(names):
            values = np.array([b.get(name, 0.0) for b in bars])
            ax.bar(range(len(bars)), values, bottom=bottoms, color=f"C{k}", label=name)
            bottoms += values
        ax.set_xticks(range(len(bars)), labels, fontsize=6)
        ax.set_ylabel("share of the axial load (%)")
        ax.set_title(group.replace("_", " / "))
        ax.legend(fontsize=6)
    return _save(figure, path)


def _sensitivity(results, path: Path) -> bool:
    import matplotlib.pyplot as plt

    variations = results["study"]["variations"]
    if not variations:
        return False
    figure, axes = plt.subplots(figsize=(5.6, 3.6))
    found = False
    for k, (construct, case) in enumerate(
        sorted(
            {
                (r["construct"], r["load_case"])
                for r in solved(results, None)
                if r["variation"] != BASELINE and r["construct"] != HEALTHY
            }
        )
    ):
        points = []
        for r in solved(results, None):
            if (r["construct"], r["load_case"]) != (construct, case) or peak(r) is None:
                continue
            factor = next((v["factor"] for v in variations if v["name"] == r["variation"]), 1.0)
            points.append((factor, peak(r)))
        if len(points) > 1:
            found = True
            points.sort()
            x, y = zip(*points, strict=True)
            axes.plot(x, y, "o-", color=f"C{k}", label=f"{construct}, {case}")
    if not found:
        plt.close(figure)
        return False
    axes.set_xlabel("factor on the varied constant")
    axes.set_ylabel("filtered peak von Mises (MPa)")
    axes.set_title(
        "Sensitivity: "
        + ", ".join(sorted({v["tissue"] + " " + v["constant"] for v in variations}))
    )
    axes.legend(fontsize=7)
    return _save(figure, path)


def _directions(frame: np.ndarray | None) -> dict[str, np.ndarray]:
    """Return the unit vector of each direction a view names: the anatomical ones from
    `frame` (rows distal, radial, dorsal), and the global axes."""
    if frame is None:
        return dict(zip("xyz", np.eye(3), strict=True)) | {
            f"-{n}": -a for n, a in zip("xyz", np.eye(3), strict=True)
        }
    distal, radial, dorsal = frame
    return {
        "distal": distal,
        "proximal": -distal,
        "radial": radial,
        "ulnar": -radial,
        "dorsal": dorsal,
        "palmar": -dorsal,
    }


def projected(
    points: np.ndarray, directions: Mapping[str, np.ndarray], up: str, toward: str
) -> tuple[np.ndarray, np.ndarray, str]:
    """Return `points` (p, 3) mm as a view sees them: their (horizontal, vertical) picture
    coordinates (p, 2) mm, with `up` drawn up and `toward` the viewer (the horizontal is
    up x toward: no mirror image), their depth toward the viewer (p,) mm, and the name of
    the direction that points right (of `directions`)."""
    right = np.cross(directions[up], directions[toward])
    across = max(directions, key=lambda n: float(directions[n] @ right))
    plane = points @ np.stack([right, directions[up]], axis=1)
    return plane, points @ directions[toward], across


def _maps(results, out_dir: Path, folder: Path) -> dict[str, Path]:
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize

    surfaces = {}
    for r in solved(results):
        file = r.get("files", {}).get("implant.npz")
        if not file or not (out_dir / file).is_file():
            continue
        with np.load(out_dir / file) as data:
            if len(data["triangles"]) == 0:
                continue
            surfaces[(r["construct"], r["load_case"])] = {k: data[k] for k in data.files}
    if not surfaces:
        return {}
    # one colour scale: up to the largest filtered peak of the study
    top = max(
        (peak(r) or 0.0) for r in solved(results) if (r["construct"], r["load_case"]) in surfaces
    )
    norm = Normalize(0.0, max(top, 1e-9))
    drawn = {}
    for (construct, case), s in sorted(surfaces.items()):
        name = f"von-mises-{construct}-{case}"
        path = folder / f"{name}.png"
        if not path.exists():
            views = VIEWS if "frame" in s else GLOBAL_VIEWS
            directions = _directions(s.get("frame"))
            figure, axes = plt.subplots(1, len(views), figsize=(8.0, 3.8))
            tri = s["triangles"]
            value = s["von_mises"][tri].mean(axis=1)
            for ax, (title, (up, toward)) in zip(axes, views, strict=True):
                plane, depth, across = projected(s["points"], directions, up, toward)
                order = np.argsort(depth[tri].mean(axis=1))  # the far side first
                polygons = plane[tri[order]]
                collection = PolyCollection(
                    polygons, array=value[order], cmap=STRESS_MAP, norm=norm, linewidths=0
                )
                ax.add_collection(collection)
                ax.autoscale_view()
                ax.set_aspect("equal")
                ax.set_title(title, fontsize=8)
                ax.set_xlabel(f"{across} (mm)", fontsize=7)
                ax.set_ylabel(f"{up} (mm)", fontsize=7)
                ax.tick_params(labelsize=6)
            figure.colorbar(collection, ax=axes, label="von Mises (MPa)", shrink=0.8)
            figure.suptitle(f"{construct} under {case}", fontsize=9)
            figure.savefig(path, dpi=110)
            plt.close(figure)
        drawn[name] = path
    return drawn
