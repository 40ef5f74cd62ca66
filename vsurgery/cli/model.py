"""``vsurgery model SOURCE --load-case NAME --out DIR``: the FE model of a construct.

    vsurgery model docs/plans/fca-dorsal.toml --load-case max-grip --out out/dorsal-grip
    vsurgery model wrist --load-case push-up --out out/healthy-push-up --mesh-size 2.5

SOURCE is a surgical plan (a ``.toml`` file: the construct it makes) or an anatomy source
(``wrist``, a folder of surfaces, a label map: the healthy construct, with the default
cartilage and ligaments). Writes into DIR, atomically: ``model.inp`` (an Abaqus/CalculiX
deck that ``ccx`` runs), ``model.vtu`` (the mesh, with part, region and material codes as
cell data, named in model.json) and ``model.json`` (`vsurgery.model.summary`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from vsurgery.model.build import BuiltModel


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``model`` subcommand."""
    from vsurgery.cli import add_output_option

    parser = subparsers.add_parser(
        "model",
        help="build the FE model of a construct under a load case",
        description="Build the finite-element model of the construct that SOURCE makes (a "
        "plan .toml, or an anatomy source such as 'wrist' for the healthy construct) under "
        "a registered load case, and write model.inp (CalculiX/Abaqus deck), model.vtu "
        "(mesh with part, region and material as cell data) and model.json (every part, "
        "spring set, tie, contact pair, connector, boundary condition and load by name). "
        "Units: mm, N, MPa.",
    )
    parser.add_argument("source", help="a plan (.toml) or an anatomy source ('wrist', a folder)")
    parser.add_argument(
        "--load-case", required=True, metavar="NAME", help="a load case (`vsurgery plugins`)"
    )
    add_output_option(parser)
    parser.add_argument(
        "--mesh-size",
        type=float,
        default=1.8,
        metavar="H",
        help="the longest element edge of the bones, mm (default 1.8, the study's)",
    )
    parser.add_argument(
        "--implant-mesh-size",
        type=float,
        default=None,
        metavar="H",
        help="the longest element edge of plates and screws, mm (default 0.8, or H if smaller)",
    )
    parser.add_argument(
        "--bone-near-screws-mesh-size",
        type=float,
        default=None,
        metavar="H",
        help="the longest element edge of bone within 3 mm of a screw's axis, mm (default: "
        "the bones' own, H)",
    )
    parser.add_argument(
        "--bone-at-joints-mesh-size",
        type=float,
        default=None,
        metavar="H",
        help="the longest element edge of bone (and so of cartilage) within 2.5 mm of the "
        "articular patches of the joints modelled by contact, or of those --refine-joint "
        "names, mm (default: the bones' own, H)",
    )
    parser.add_argument(
        "--refine-joint",
        action="append",
        default=None,
        metavar="JOINT",
        help="a joint --bone-at-joints-mesh-size applies to, e.g. scaphoid-trapezium "
        "(repeatable; default: every joint modelled by contact)",
    )
    parser.add_argument(
        "--envelope",
        type=float,
        default=0.1,
        metavar="MM",
        help="how far meshed surfaces may lie from the construct's, mm (default 0.1)",
    )
    parser.add_argument(
        "--cartilage-material",
        choices=("table-1", "eq-1"),
        default="table-1",
        help="the cartilage's constants: the study's Table 1 (default) or its Eq. 1",
    )
    parser.add_argument(
        "--solve",
        nargs="?",
        const="embedded",
        default=None,
        metavar="SOLVER",
        help="also solve the model (embedded, the default, or calculix) and write "
        "solution.vtu, solution.json and evaluation.json (joint forces, load shares, implant "
        "stresses)",
    )
    parser.add_argument(
        "--artefact-filter",
        choices=("interface", "percentile", "none"),
        default="interface",
        help="which implant elements the filtered peak stress leaves out: those above 500 MPa "
        "at the bonded plate-screw interface (the study's rule, default), those above the "
        "99th percentile, or none",
    )
    parser.add_argument(
        "--load-scale",
        type=float,
        default=1.0,
        metavar="F",
        help="every force of the load case times F (default 1; 0.1: a tenth of it, which "
        "CalculiX solves where the whole grip it does not; 0.001: what a solver carries at "
        "rest)",
    )
    parser.add_argument(
        "--joint-gaps",
        choices=("closed", "geometric"),
        default="closed",
        help="the cartilage layers of a joint in contact: closed from the start wherever "
        "they face each other (a clearance of 0, default), or at the gaps they are meshed "
        "with (which CalculiX reads as the embedded solver does: docs/calculix-crosscheck.md)",
    )
    parser.add_argument(
        "--joint-parameter",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the joint model (repeatable): the wrist's scaphotrapezial=springs "
        "(default) or scaphotrapezial=contact, how its scaphotrapezial and scaphotrapezoidal "
        "joints are modelled",
    )
    parser.add_argument(
        "--parameter",
        "-p",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a load case parameter (repeatable): -p extension=20",
    )
    parser.set_defaults(run=run)


def parse_parameters(pairs: list[str]) -> dict[str, object]:
    """Return NAME=VALUE pairs as a table, the values read as TOML values (numbers,
    booleans, quoted text) or else as text."""
    import tomllib

    from vsurgery.errors import InputError

    out: dict[str, object] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--parameter {pair!r}: expected NAME=VALUE")
        try:
            out[name.strip()] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            out[name.strip()] = value
    return out


def construct_of(source: str, registry):
    """Return the checked construct of SOURCE (a plan file or an anatomy source) and the
    plan as plain data."""
    from vsurgery.surgery.plan import SurgicalPlan

    if source.endswith(".toml"):
        plan = SurgicalPlan.from_toml(source)
    else:
        plan = SurgicalPlan(anatomy=source, steps=(), name="healthy")
    return plan.run(registry), plan.to_dict()


def write_solution(built: BuiltModel, solution, folder: Path, artefacts=None) -> dict:
    """Write solution.vtu, solution.json and evaluation.json of `solution` (of the model
    `built`) into `folder`; return evaluation.json's data."""
    from vsurgery.io import write_json
    from vsurgery.report.evaluation import evaluate
    from vsurgery.solvers.solution import write_solution_json, write_solution_vtu

    evaluation = evaluate(built, solution, artefacts)
    write_solution_vtu(built.model, solution, folder / "solution.vtu")
    write_solution_json(built.model, solution, folder / "solution.json")
    write_json(folder / "evaluation.json", evaluation)
    return evaluation


def run(args: argparse.Namespace) -> int:
    """Build the model and write its files; return 0."""
    from vsurgery.cli import registry_from, show_solver_progress
    from vsurgery.errors import SolverError
    from vsurgery.model.build import ModelSettings, build_model
    from vsurgery.model.joints import JointContactSettings
    from vsurgery.model.materials import MaterialLibrary
    from vsurgery.model.output import write_model
    from vsurgery.report.evaluation import ArtefactFilter, summary_line

    implant = args.implant_mesh_size
    if implant is None:
        implant = min(0.8, args.mesh_size)
    settings = ModelSettings(
        mesh_size=args.mesh_size,
        implant_mesh_size=implant,
        bone_near_screws_mesh_size=args.bone_near_screws_mesh_size,
        bone_at_joints_mesh_size=args.bone_at_joints_mesh_size,
        refined_joints=args.refine_joint,
        envelope=args.envelope,
        materials=MaterialLibrary.study(args.cartilage_material),
        load_scale=args.load_scale,
        joint_parameters=parse_parameters(args.joint_parameter),
        joints=JointContactSettings(clearance=0.0 if args.joint_gaps == "closed" else None),
    )
    registry = registry_from(args)
    parameters = parse_parameters(args.parameter)
    # Names first: an unknown load case or parameter is said before any meshing.
    registry.load_case(args.load_case).resolve(parameters)
    solver = None
    if args.solve is not None:
        solver = registry.solver(args.solve)
        missing = solver.available()
        if missing is not None:
            raise SolverError(f"solver {args.solve!r} cannot run here: {missing}")
    construct, plan = construct_of(args.source, registry)
    built = build_model(construct, registry, args.load_case, parameters, settings)
    write_model(built, args.output.path("."), plan)
    if solver is not None:
        show_solver_progress()
        solution = solver.solve(built.model, registry=registry)
        evaluation = write_solution(
            built, solution, args.output.path("."), ArtefactFilter(rule=args.artefact_filter)
        )
        print(summary_line(evaluation))
    totals = built.model
    print(
        f"{args.load_case} on {plan.get('name') or args.source}: {totals.n_elements} elements, "
        f"{totals.n_nodes} nodes, {len(totals.springs)} spring sets, {len(totals.ties)} ties, "
        f"{len(totals.contacts)} contact pairs; meshed in {built.seconds['mesh']:.1f} s"
    )
    written = "model.inp, model.vtu, model.json"
    if solver is not None:
        written += ", solution.vtu, solution.json, evaluation.json"
    print(f"wrote {written} to {args.out}")
    return 0
