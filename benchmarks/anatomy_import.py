"""Measure anatomy import: the shipped wrist (cold and warm cache) and a 256^3 label map
with 15 labels. Prints wall times; run with the machine otherwise idle and note `uptime`.

    .venv/bin/python benchmarks/anatomy_import.py [--skip-wrist] [--skip-label-map]

Targets (issue 3): the shipped wrist loaded and checked in under 5 s, on a fresh machine
too (its default forearm and joints are prebuilt package data); the label map to surfaces
in under 60 s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def shipped_wrist() -> None:
    with tempfile.TemporaryDirectory() as cache:
        os.environ["VSURGERY_CACHE_DIR"] = cache
        from vsurgery_wrist.forearm import ForearmShape

        from vsurgery.anatomy import load_anatomy
        from vsurgery.plugins.registry import Registry

        registry = Registry()

        runs = [
            ("cold cache (prebuilt forearm and joints)", {}),
            ("warm cache", {}),
            # Any other shape is synthesised and its joints found: the first time is slow.
            ("other shape, cold cache (synthesis + joints)", {"cartilage_mm": 0.9}),
            ("other shape, warm cache", {"cartilage_mm": 0.9}),
        ]
        for run, shape in runs:
            start = time.perf_counter()
            anatomy = load_anatomy("wrist", registry, forearm_shape=ForearmShape(**shape))
            elapsed = time.perf_counter() - start
            print(
                f"shipped wrist, {run}: {elapsed:.1f} s "
                f"({len(anatomy.bones)} bones, {sum(len(b.faces) for b in anatomy)} triangles, "
                f"{len(anatomy.joints)} joints)"
            )


def label_map(size: int = 256, labels: int = 15, spacing: float = 0.3) -> None:
    """15 ellipsoidal bones of 4 to 12 mm semi-axes packed in a 256^3 image, 0.3 mm voxels."""
    import nibabel
    from vsurgery_wrist.names import BONE_NAMES

    from vsurgery.anatomy.label_map import load_label_map

    rng = np.random.default_rng(3)
    volume = np.zeros((size,) * 3, dtype=np.int16)
    grid = np.indices((size,) * 3, sparse=True)
    # A 3 x 5 lattice of bones across the image, each an ellipsoid of random axes.
    centres = [
        (x, y, size / 2)
        for x in np.linspace(0.2, 0.8, 3) * size
        for y in np.linspace(0.12, 0.88, 5) * size
    ]
    for value, centre in enumerate(centres[:labels], 1):
        axes = rng.uniform(4.0, 12.0, 3) / spacing
        axes[:2] = np.minimum(axes[:2], [0.14 * size, 0.08 * size])
        inside = sum(((g - c) / a) ** 2 for g, c, a in zip(grid, centre, axes, strict=True)) <= 1
        volume[inside] = value
    affine = np.diag([spacing, spacing, spacing, 1.0])
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "labels.nii.gz"
        nibabel.save(nibabel.Nifti1Image(volume, affine), path)
        table = {v: BONE_NAMES[v - 1] for v in range(1, labels + 1)}
        start = time.perf_counter()
        anatomy = load_label_map(path, labels=table, side="right")
        elapsed = time.perf_counter() - start
    print(
        f"label map {size}^3, {labels} labels, {spacing} mm voxels: {elapsed:.1f} s "
        f"({sum(len(b.faces) for b in anatomy)} triangles, all closed: "
        f"{all(b.mesh.is_volume for b in anatomy)})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-wrist", action="store_true")
    parser.add_argument("--skip-label-map", action="store_true")
    args = parser.parse_args()
    print(f"load average: {os.getloadavg()[0]:.2f} (1 min), cores: {os.cpu_count()}")
    if not args.skip_wrist:
        shipped_wrist()
    if not args.skip_label_map:
        label_map()


if __name__ == "__main__":
    main()
