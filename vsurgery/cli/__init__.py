"""The ``vsurgery`` command line.

Each subcommand lives in a module of this package named in `COMMANDS`; the module's
`register(subparsers)` adds its parser and sets ``run`` to a function of the parsed
arguments that returns the exit status. Errors a user can cause (`VSurgeryError`) print one
or two lines and exit 2; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from vsurgery import __version__
from vsurgery.errors import VSurgeryError

#: Subcommand modules, in the order ``vsurgery --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "vsurgery.cli.plugins",
    "vsurgery.cli.anatomy",
    "vsurgery.cli.plan",
    "vsurgery.cli.model",
    "vsurgery.cli.solve",
)

EXIT_USER_ERROR = 2
EXIT_INTERNAL_ERROR = 1


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of every subcommand."""
    parser = argparse.ArgumentParser(
        prog="vsurgery",
        description="Virtual orthopaedic surgery with finite-element evaluation "
        "(units: mm, N, MPa, s).",
    )
    parser.add_argument("--version", action="version", version=f"vsurgery {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug messages")
    parser.add_argument(
        "--block",
        metavar="PLUGIN",
        action="append",
        default=[],
        help="do not load this plugin (entry-point or module name); repeatable",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module_name in COMMANDS:
        importlib.import_module(module_name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with `argv` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.debug else logging.WARNING,
        format="vsurgery: %(levelname)s: %(message)s",
    )
    try:
        return int(args.run(args) or 0)
    except VSurgeryError as exc:
        if args.debug:
            raise
        print(f"vsurgery: error: {exc}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("vsurgery: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"vsurgery: internal error: {type(exc).__name__}: {exc}\n"
            "This is a bug in vsurgery or a plugin; rerun with --debug for the traceback.",
            file=sys.stderr,
        )
        return EXIT_INTERNAL_ERROR


def registry_from(args: argparse.Namespace):  # -> Registry, imported lazily
    """Return a registry built with the global options (``--block``) of `args`."""
    from vsurgery.plugins.manager import get_plugin_manager
    from vsurgery.plugins.registry import Registry

    return Registry(get_plugin_manager(blocked=args.block))
