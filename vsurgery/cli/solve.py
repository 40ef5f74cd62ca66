"""``vsurgery solve DECK.inp --solver embedded|calculix --out DIR``: solve an input deck.

Reads an Abaqus/CalculiX deck (`vsurgery.fe.deck.read_deck`), solves it with the named
solver back end, and writes ``solution.vtu`` (fields for ParaView, with the deck's numbers
as ``node_id`` and ``element_id``) and ``solution.json`` (what the deck's ``*NODE PRINT`` and
``*EL PRINT`` ask for, keyed by node and element number, and the solver's log) into DIR,
atomically. The files are the same whichever solver ran.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vsurgery.cli import add_output_option

DEFAULT_SOLVER = "embedded"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``solve`` subcommand."""
    parser = subparsers.add_parser(
        "solve",
        help="solve an Abaqus/CalculiX input deck",
        description="Solve an Abaqus/CalculiX input deck (.inp, units mm, N, MPa) and write "
        "solution.vtu and solution.json into the output folder. The common static keywords of "
        "the CalculiX 2.20 manual are read (*NODE, *ELEMENT C3D4/C3D10/C3D6/C3D15/C3D8/C3D20 "
        "and SPRINGA, *NSET, *ELSET, *SURFACE, *MATERIAL, *ELASTIC, *HYPERELASTIC NEO HOOKE, "
        "*SOLID SECTION, *SPRING, *TIE, *TRANSFORM, *SURFACE INTERACTION, *SURFACE BEHAVIOR, "
        "*FRICTION, *CONTACT PAIR, *BOUNDARY, *STEP, *STATIC, *CLOAD, *DLOAD, *DSLOAD, "
        "*NODE PRINT, *EL PRINT, *INCLUDE, *AMPLITUDE, *EQUATION, ...); keywords that cannot "
        "change a static answer (*DENSITY) are skipped with a warning; any other is an error "
        "naming its line. docs/decks.md lists them all.",
    )
    parser.add_argument("deck", type=Path, help="the input deck (.inp)")
    parser.add_argument(
        "--solver",
        default=DEFAULT_SOLVER,
        help=f"solver back end: embedded (built in) or calculix (runs ccx); default "
        f"{DEFAULT_SOLVER}; `vsurgery plugins` lists all",
    )
    for option, kind in (("--max-nodes", "nodes"), ("--max-elements", "elements")):
        parser.add_argument(
            option,
            type=int,
            metavar="N",
            help=f"refuse a deck of more than N {kind} as it is read (default: a million, far "
            "beyond the models solved here; raise it for a deck meant to be that large)",
        )
    add_output_option(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Solve the deck and write the solution files; return 0."""
    from vsurgery.cli import registry_from, show_solver_progress
    from vsurgery.errors import SolverError
    from vsurgery.fe.deck import read_deck
    from vsurgery.solvers.solution import write_solution_json, write_solution_vtu

    limits = {"max_nodes": args.max_nodes, "max_elements": args.max_elements}
    model = read_deck(args.deck, **{k: v for k, v in limits.items() if v is not None})
    registry = registry_from(args)
    solver = registry.solver(args.solver)
    missing = solver.available()
    if missing is not None:
        raise SolverError(f"solver {args.solver!r} cannot run here: {missing}")
    show_solver_progress()
    solution = solver.solve(model, registry=registry)
    write_solution_vtu(model, solution, args.output.path("solution.vtu"))
    write_solution_json(model, solution, args.output.path("solution.json"))
    peak = float(solution.von_mises.max())
    largest = float(abs(solution.displacement).max())
    print(
        f"{args.deck.name}: solved by {solution.solver} {solution.version} in "
        f"{len(solution.increments)} increment(s); largest displacement component "
        f"{largest:.6g} mm, peak nodal von Mises {peak:.6g} MPa"
    )
    print(f"wrote {args.out / 'solution.vtu'} and {args.out / 'solution.json'}")
    return 0
