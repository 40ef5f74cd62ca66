"""The ``vsurgery`` command line.

Each subcommand lives in a module of this package named in `COMMANDS`; the module's
`register(subparsers)` adds its parser and sets ``run`` to a function of the parsed
arguments that returns the exit status. What every command gets from `main`:

- Errors a user can cause (`VSurgeryError`) print one or two lines and exit 2; anything
  else is a bug and exits 1 ("internal error"); ``--debug`` shows the traceback.
- Ctrl-C (SIGINT) and SIGTERM stop the command wherever it is (`vsurgery.interrupts`) and
  exit 130 and 143, with nothing written.
- A command that writes a folder calls `add_output_option` on its parser: `main` opens
  ``--out`` (a `vsurgery.io.OutputFolder`) before the command runs, so a folder that cannot
  be written is refused before any work, and hands it to the command as ``args.output``.
  The command writes its files to ``args.output.path("name")``; when it returns, the whole
  folder is swapped in at once; if it raises or is interrupted, ``--out`` is left as it was.
- A warning from a library reaches the user as one line, not as Python prints it.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import signal
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path

from vsurgery import __version__
from vsurgery.errors import VSurgeryError
from vsurgery.interrupts import run_interruptibly

#: Subcommand modules, in the order ``vsurgery --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "vsurgery.cli.plugins",
    "vsurgery.cli.anatomy",
    "vsurgery.cli.plan",
    "vsurgery.cli.model",
    "vsurgery.cli.solve",
    "vsurgery.cli.study",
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
    if not args.debug:
        # trimesh's own warnings are about its internals (a slow fallback and its
        # traceback, logged when a signal interrupted one of its loops), not the user's input
        logging.getLogger("trimesh").setLevel(logging.ERROR)
    try:
        with _warnings_in_one_line(args.debug):
            return run_interruptibly(lambda: _run(args))
    except VSurgeryError as exc:
        if args.debug:
            raise
        return report_error(exc)
    except KeyboardInterrupt as exc:
        if args.debug:
            raise
        print("vsurgery: interrupted; nothing was written", file=sys.stderr)
        return 128 + getattr(exc, "signal", signal.SIGINT)
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"vsurgery: internal error: {type(exc).__name__}: {exc}\n"
            "This is a bug in vsurgery or a plugin; rerun with --debug for the traceback.",
            file=sys.stderr,
        )
        return EXIT_INTERNAL_ERROR


def add_output_option(parser: argparse.ArgumentParser, help: str = "output folder") -> None:
    """Give a command ``--out DIR``, opened by `main` before the command runs and handed
    to it as ``args.output`` (a `vsurgery.io.OutputFolder`): see the module."""
    parser.add_argument(
        "--out",
        required=True,
        type=Path,
        metavar="DIR",
        help=f"{help}; created, or replaced whole if vsurgery wrote it (a folder holding "
        "other files is refused)",
    )
    parser.set_defaults(writes_output=True)


def report_error(error: VSurgeryError) -> int:
    """Print a user's error as the command line does and return its exit status (2): for
    a command that publishes its output and still fails (``plan --write-failed``)."""
    print(f"vsurgery: error: {error}", file=sys.stderr)
    return EXIT_USER_ERROR


def _run(args: argparse.Namespace) -> int:
    if not getattr(args, "writes_output", False):
        return int(args.run(args) or 0)
    from vsurgery.io import OutputFolder

    with OutputFolder(args.out) as output:
        args.output = output
        return int(args.run(args) or 0)


@contextlib.contextmanager
def _warnings_in_one_line(debug: bool) -> Iterator[None]:
    """Show a library's warning as one line saying where it came from (``--debug``: as
    Python shows it); vsurgery checks its inputs so that none should come."""
    if debug:
        yield
        return

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        logging.getLogger("vsurgery").warning(
            "%s (%s in %s, line %d; please report it)",
            message,
            category.__name__,
            Path(filename).name,
            lineno,
        )

    shown = warnings.showwarning
    warnings.showwarning = show
    try:
        yield
    finally:
        warnings.showwarning = shown


def registry_from(args: argparse.Namespace):  # -> Registry, imported lazily
    """Return a registry built with the global options (``--block``) of `args`."""
    from vsurgery.plugins.manager import get_plugin_manager
    from vsurgery.plugins.registry import Registry

    return Registry(get_plugin_manager(blocked=args.block))


class _ProgressHandler(logging.StreamHandler):
    """Write log records to whatever `sys.stderr` is when they are emitted (a handler
    bound to the stderr of the first call would keep writing there: in one process, as
    the tests run the CLI, later calls find the logger set up and add none)."""

    def __init__(self) -> None:
        super().__init__()
        self.setFormatter(logging.Formatter("vsurgery: %(message)s"))

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:  # the base class sets it; stderr is looked up instead
        pass


def show_solver_progress() -> None:
    """Print each solver increment on stderr as it converges (a wrist takes minutes);
    under ``--debug`` every Newton iteration is shown already."""
    logger = logging.getLogger("vsurgery.solvers")
    if logger.getEffectiveLevel() <= logging.INFO:
        return
    logger.handlers = [h for h in logger.handlers if not isinstance(h, _ProgressHandler)]
    logger.addHandler(_ProgressHandler())
    logger.setLevel(logging.INFO)
    logger.propagate = False
