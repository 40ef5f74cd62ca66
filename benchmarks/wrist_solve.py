"""Measure solving the six wrist models (healthy, dorsal, radial x max-grip, push-up) with
the embedded solver: wall time split by phase, Newton iterations, increments, peak memory,
equilibrium and the stabilisation's energy share. Run with the machine otherwise idle and
note `uptime`.

    .venv/bin/python benchmarks/wrist_solve.py [--mesh-size 5] [--only healthy:push-up]

Targets (issue 12): each of the six at h = 1.8 mm in under 15 minutes and 16 GiB on 2
cores. Each solve runs in its own process, so that its peak memory is its own; the meshes
come from the cache (benchmarks/fe_model.py measures meshing).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

PLANS = Path(__file__).parents[1] / "plugins" / "wrist" / "vsurgery_wrist" / "studies" / "fca"
CONSTRUCTS = {
    "healthy": "wrist",
    "dorsal": str(PLANS / "fca-dorsal.toml"),
    "radial": str(PLANS / "fca-radial.toml"),
}

CHILD = """
import json, resource, sys, time
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.surgery.plan import SurgicalPlan
from vsurgery.model.build import ModelSettings, build_model
from vsurgery.report.evaluation import evaluate

def phases(diagnostics, seconds):
    # the solve's seconds by phase (assembly, contact, linear solves), and the rest of
    # Newton's work (reductions, line searches, bookkeeping) as newton_other
    split = {k[: -len("_seconds")]: v for k, v in diagnostics.items()
             if k.endswith("_seconds") and k != "linear_solve_seconds"}
    return split | {"newton_other": seconds - sum(split.values())}

source, case, size = sys.argv[1], sys.argv[2], float(sys.argv[3])
registry = Registry(get_plugin_manager())
plan = (SurgicalPlan.from_toml(source) if source.endswith(".toml")
        else SurgicalPlan(anatomy=source, steps=(), name="healthy"))
construct = plan.run(registry)
implant = 1.2 if size >= 5 else min(0.8, size)
settings = ModelSettings(mesh_size=size, implant_mesh_size=implant, envelope=min(0.4, size / 12))
start = time.perf_counter()
built = build_model(construct, registry, case, settings=settings)
build = time.perf_counter() - start
start = time.perf_counter()
try:
    solution = registry.solver("embedded").solve(built.model, registry=registry)
    error = None
except Exception as exc:  # a failed solve is a figure too
    solution, error = None, str(exc)
seconds = time.perf_counter() - start
kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
row = {"nodes": built.model.n_nodes, "dof": 3 * built.model.n_nodes, "build_s": build,
       "solve_s": seconds, "peak_GiB": kb / 2**20, "error": error}
if solution is not None:
    ev = evaluate(built, solution)
    row |= {"increments": ev["solver"]["increments"],
            "newton": ev["solver"]["newton_iterations"],
            "equilibrium": ev["equilibrium_error"],
            "phases_s": phases(ev["solver"]["diagnostics"], seconds),
            "stabilisation_share": ev["solver"]["diagnostics"].get("stabilisation_energy_share"),
            "load_share": ev["load_share"],
            "implant_peak_MPa": ev.get("implant", {}).get("peak_von_mises_MPa")}
print(json.dumps(row))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-size", type=float, default=5.0)
    parser.add_argument("--only", action="append", default=[], help="CONSTRUCT:LOADCASE")
    args = parser.parse_args()
    cases = args.only or [f"{c}:{lc}" for c in CONSTRUCTS for lc in ("max-grip", "push-up")]
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    for case in cases:
        construct, load_case = case.split(":")
        out = subprocess.run(
            [sys.executable, "-c", CHILD, CONSTRUCTS[construct], load_case, str(args.mesh_size)],
            capture_output=True,
            text=True,
        )
        lines = out.stdout.strip().splitlines()
        row = json.loads(lines[-1]) if lines else {"error": out.stderr.strip()[-300:]}
        print(f"{construct:8s} {load_case:9s} {json.dumps(row)}", flush=True)


if __name__ == "__main__":
    main()
