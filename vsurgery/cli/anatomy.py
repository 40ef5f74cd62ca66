"""``vsurgery anatomy``: import bones from a segmentation and show them.

    vsurgery anatomy import SOURCE --out DIR   one STL per bone + anatomy.json
    vsurgery anatomy show SOURCE [--png FILE]  a table of bones and joints, and a picture

SOURCE is ``wrist`` (the shipped wrist; ``wrist-left`` its mirror image), a folder of
surface files, or a label map (.nii, .nii.gz, .nrrd).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vsurgery.cli import add_output_option

SOURCE_HELP = (
    "'wrist' (the shipped wrist), 'wrist-left', a folder of one STL/PLY/OBJ/OFF per bone, "
    "or a label map (.nii, .nii.gz, .nrrd)"
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``anatomy`` subcommand and its ``import`` and ``show`` actions."""
    parser = subparsers.add_parser(
        "anatomy",
        help="import segmented bones, check and describe them",
        description="Import segmented bones (or the shipped wrist), check and repair them, "
        "and describe them: landmarks, anatomical frame, joints. Units: mm.",
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    importing = actions.add_parser(
        "import",
        help="write one STL per bone and anatomy.json",
        description="Read SOURCE, check it, and write one STL per bone (mm) and anatomy.json "
        "(frame, landmarks, joints with their surfaces and gaps, the import log) into DIR.",
    )
    _source_options(importing)
    add_output_option(importing)
    importing.set_defaults(run=run_import)
    showing = actions.add_parser(
        "show",
        help="print the bones and joints, draw the bones",
        description="Read SOURCE and print a table (bone, triangles, volume, watertight, "
        "neighbours with their gaps) and the import log; draw the bones from the dorsal, "
        "radial and palmar views into a PNG (off-screen).",
    )
    _source_options(showing)
    showing.add_argument(
        "--png", type=Path, default=Path("anatomy.png"), help="picture to write (anatomy.png)"
    )
    showing.set_defaults(run=run_show)


def _source_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="SOURCE", help=SOURCE_HELP)
    parser.add_argument(
        "--units", choices=("mm", "m"), help="units of the input's coordinates (default mm)"
    )
    parser.add_argument("--labels", metavar="FILE", help="label table of a label map")
    parser.add_argument("--mapping", metavar="FILE", help="file-to-bone mapping of a folder")
    parser.add_argument("--side", choices=("right", "left"), help="which side, if not read")
    parser.add_argument(
        "--region",
        metavar="NAME",
        help="the region a folder's or label map's bones are of (default: the first installed)",
    )
    parser.add_argument(
        "--require",
        metavar="BONE",
        nargs="+",
        default=[],
        help="bones that must be present (what you do next needs them)",
    )
    parser.add_argument("--importer", metavar="NAME", help="importer to use (default: by SOURCE)")


def load_from_args(args: argparse.Namespace):  # -> Anatomy, imported lazily
    """Return the anatomy named by the parsed source options."""
    from vsurgery.anatomy.load import load_anatomy
    from vsurgery.cli import registry_from

    options = {
        key: value
        for key, value in (
            ("units", args.units),
            ("labels", args.labels),
            ("mapping", args.mapping),
            ("side", args.side),
        )
        if value is not None
    }
    anatomy = load_anatomy(
        args.source, registry_from(args), importer=args.importer, region=args.region, **options
    )
    if args.require:
        anatomy.require(args.require, "--require")
    return anatomy


def run_import(args: argparse.Namespace) -> int:
    """Import SOURCE into --out; print the log and what was written; return 0."""
    from vsurgery.anatomy.export import write_anatomy

    anatomy = load_from_args(args)
    written = write_anatomy(anatomy, args.output)
    for note in anatomy.log:
        print(note)
    print(f"wrote {len(written) - 1} bones and anatomy.json to {args.out}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    """Print the bone table and the log, write the picture; return 0."""
    from vsurgery.io import check_output_file
    from vsurgery.report.render import Part, bone_colour, render_views

    check_output_file(args.png, "--png")
    anatomy = load_from_args(args)
    print(bone_table(anatomy))
    for note in anatomy.log:
        print(note)
    parts = [Part(b.mesh, bone_colour(anatomy.region, b.name), b.name) for b in anatomy]
    region = "" if anatomy.region is None else f" {anatomy.region.name}"
    title = f"{anatomy.metadata.get('source', args.source)} ({anatomy.side}{region})"
    render_views(parts, anatomy.frame, args.png, title=title)
    print(f"picture: {args.png}")
    return 0


def bone_table(anatomy) -> str:
    """Return the table of bones: triangles, volume, watertight, neighbours with gaps."""
    rows = [("bone", "triangles", "volume mm^3", "watertight", "neighbours (min gap mm)")]
    for bone in anatomy:
        neighbours = ", ".join(
            f"{j.other(bone.name)} {j.min_gap:.2f}" for j in anatomy.joints_of(bone.name)
        )
        rows.append(
            (
                bone.name,
                str(len(bone.faces)),
                f"{bone.volume:.1f}",
                "yes" if bone.mesh.is_watertight else "NO",
                neighbours or "-",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    return "\n".join(
        "  ".join(
            cell.ljust(w) if i == 0 else cell.rjust(w)
            for i, (cell, w) in enumerate(zip(r[:4], widths, strict=True))
        )
        + "  "
        + r[4]
        for r in rows
    )
