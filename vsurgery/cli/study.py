"""``vsurgery run STUDY --out DIR`` and ``vsurgery init NAME DIR``: a comparative study."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from vsurgery.errors import InputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` and ``init`` subcommands."""
    from vsurgery.cli import add_output_option

    parser = subparsers.add_parser(
        "run",
        help="run a comparative study and write its report",
        description="Run every construct of STUDY (a study .toml, or the name of one a "
        "plugin ships, such as 'fca') under every load case and variation: plan, mesh, "
        "solve and evaluate each (runs already done with the same inputs are read from the "
        "cache), then write results.json, report.md and report.html into DIR, with each "
        "run's solution.vtu, evaluation.json and model.json under DIR/runs/.",
    )
    parser.add_argument("study", help="a study file (.toml) or a shipped study's name")
    add_output_option(parser)
    parser.add_argument(
        "--full",
        action="store_true",
        help="the study's full resolution (bones at 1.8 mm) instead of the study file's",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="compute the runs on N local worker processes side by side (a Dask cluster "
        "the study starts, listening on loopback only); default: one after the other in "
        "this process",
    )
    where.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="send the runs to an existing Dask cluster (its workers need vsurgery, the "
        "same plugins and the study's folder at the same path)",
    )
    parser.set_defaults(run=run)
    init = subparsers.add_parser(
        "init",
        help="copy a shipped study into a folder to edit",
        description="Copy the study NAME that a plugin ships (with the plans beside it) "
        "into DIR, which must not exist; run it with `vsurgery run DIR/NAME.toml`.",
    )
    init.add_argument("name", help="a shipped study (`vsurgery plugins` lists them)")
    init.add_argument("folder", type=Path, metavar="DIR", help="a new folder")
    init.set_defaults(run=run_init)


def run(args: argparse.Namespace) -> int:
    """Run the study; print the path of the report."""
    from vsurgery.cli import registry_from, show_solver_progress
    from vsurgery.study.cluster import Cluster
    from vsurgery.study.runner import run_study
    from vsurgery.study.spec import study_of

    registry = registry_from(args)
    study = study_of(args.study, registry)
    cluster = None
    if args.workers is not None or args.scheduler is not None:
        cluster = Cluster(args.scheduler, args.workers, tuple(args.block))
    out = args.output.path(".")
    show_solver_progress()  # a run takes minutes: each increment as it converges
    results = run_study(study, registry, out, full=args.full, cluster=cluster)
    written = []
    for name in study.reporters:
        written += registry.reporter(name).write(results, out)
    solved = sum(1 for r in results["runs"] if r["status"] == "solved")
    print(
        f"study {study.name}: {solved} of {len(results['runs'])} runs solved "
        f"in {results['seconds']:.0f} s"
    )
    report = "report.html" if "html" in study.reporters else "results.json"
    print(f"report: {args.out / report}")
    return 0


def run_init(args: argparse.Namespace) -> int:
    """Copy a shipped study's folder to DIR."""
    from vsurgery.cli import registry_from

    shipped = registry_from(args).study(args.name)
    if args.folder.exists():
        raise InputError(f"{args.folder} exists: give a new folder to copy the study into")
    source = shipped.path.parent
    shutil.copytree(source, args.folder, ignore=shutil.ignore_patterns("__pycache__"))
    print(
        f"copied {shipped.name} to {args.folder}; run it with "
        f"`vsurgery run {args.folder / shipped.path.name} --out OUT`"
    )
    return 0
