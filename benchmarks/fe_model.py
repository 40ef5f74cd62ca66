"""Measure building the wrist FE model: meshing cold (empty cache) and cached, the element
counts per part, and peak memory. Run with the machine otherwise idle and note `uptime`.

    .venv/bin/python benchmarks/fe_model.py [--source docs/plans/fca-dorsal.toml]
        [--load-case max-grip] [--mesh-size 1.8]

Targets (issue 11): the full model at h = 1.8 mm meshed in under 3 minutes and 8 GiB on 2
cores (the study's mesh had 352 050 elements), and built in under 10 s when the meshes are
cached. Each build runs in its own process, so that peak memory (getrusage, the process and
its meshing workers) is its own.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = """
import json, resource, sys, time
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.surgery.plan import SurgicalPlan
from vsurgery.model.build import ModelSettings, build_model
from vsurgery.model.summary import model_summary

source, case, size = sys.argv[1], sys.argv[2], float(sys.argv[3])
registry = Registry(get_plugin_manager())
plan = (SurgicalPlan.from_toml(source) if source.endswith(".toml")
        else SurgicalPlan(anatomy=source, steps=()))
construct = plan.run(registry)
start = time.perf_counter()
built = build_model(construct, registry, case, settings=ModelSettings(mesh_size=size))
seconds = time.perf_counter() - start
summary = model_summary(built)
parts = {name: (p["elements"], p["nodes"]) for name, p in summary["parts"].items()}
kb = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
         resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
print(json.dumps({"seconds": seconds, "stages": built.seconds, "totals": summary["totals"],
                  "parts": parts, "peak_GiB": kb / 2**20}))
"""


def run(source: str, case: str, size: float, cache: str) -> dict:
    environment = dict(os.environ, VSURGERY_CACHE_DIR=cache)
    output = subprocess.run(
        [sys.executable, "-c", CHILD, source, case, str(size)],
        env=environment,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return json.loads(output.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", default="docs/plans/fca-dorsal.toml")
    parser.add_argument("--load-case", default="max-grip")
    parser.add_argument("--mesh-size", type=float, default=1.8)
    args = parser.parse_args()
    print(f"load before: {os.getloadavg()}")
    with tempfile.TemporaryDirectory() as cache:
        for label in ("cold cache", "cached"):
            figures = run(args.source, args.load_case, args.mesh_size, cache)
            stages = ", ".join(f"{k} {v:.1f} s" for k, v in figures["stages"].items())
            totals = figures["totals"]
            print(
                f"{label}: {figures['seconds']:.1f} s ({stages}), peak "
                f"{figures['peak_GiB']:.2f} GiB, {totals['elements']} elements "
                f"({totals['by_type']}), {totals['nodes']} nodes, "
                f"{totals['degrees_of_freedom']} DOF"
            )
        for name, (elements, nodes) in sorted(figures["parts"].items()):
            print(f"  {name:32s} {elements:8d} elements {nodes:8d} nodes")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
