"""``vsurgery plugins``: list every installed plugin, hook by hook."""

from __future__ import annotations

import argparse
import json
import sys

from vsurgery.plugins.registry import KIND_NAMES, iter_all
from vsurgery.plugins.types import HOOK_TYPES


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plugins`` subcommand."""
    parser = subparsers.add_parser(
        "plugins",
        help="list installed plugins, hook by hook",
        description="List every descriptor each installed plugin provides, hook by hook, "
        "with the plugin's distribution and version, and the plugins that failed to import.",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Print the plugin table (or JSON); return 0."""
    from vsurgery.cli import registry_from

    registry = registry_from(args)
    rows = [
        {
            "hook": hook,
            "kind": KIND_NAMES[kind],
            "name": entry.descriptor.name,
            "description": entry.descriptor.description,
            "plugin": entry.plugin,
            "distribution": entry.distribution.name,
            "version": entry.distribution.version,
        }
        for hook, kind, entry in iter_all(registry)
    ]
    failures = [
        {
            "plugin": f.plugin,
            "distribution": f.distribution.name,
            "version": f.distribution.version,
            "reason": f.reason,
        }
        for f in registry.manager.failures
    ]
    if args.json:
        json.dump({"plugins": rows, "failed": failures}, sys.stdout, indent=1)
        print()
        return 0
    for hook in HOOK_TYPES:
        print(hook)
        hook_rows = [r for r in rows if r["hook"] == hook]
        if not hook_rows:
            print("  (none installed)")
        width = max((len(r["name"]) for r in hook_rows), default=0)
        for r in hook_rows:
            print(
                f"  {r['name']:<{width}}  {r['description']}  ({r['distribution']} {r['version']})"
            )
    for f in failures:
        print(
            f"failed: plugin {f['plugin']!r} from {f['distribution']} {f['version']}: "
            f"{f['reason']}",
        )
    return 0
