"""Measure a whole surgical plan on the shipped wrist: the reference study's dorsal and
radial constructs (docs/plans), checks and the 0-40 deg impingement sweep included.
Prints wall times per stage; run with the machine otherwise idle and note `uptime`.

    .venv/bin/python benchmarks/surgery_plan.py [--repeat N] [--cohort]

Target (issue 4): a whole plan with either plate, checks and sweep included, under 10 s
on the shipped wrist; with `--cohort` also on the left wrist and the shipped wrist scaled
by 0.9 and 1.1 (issue 16). Loading the wrist itself (issue 3's benchmark) is timed apart.
"""

from __future__ import annotations

import argparse
import itertools
import time
from dataclasses import replace
from pathlib import Path

PLANS = Path(__file__).parents[1] / "docs" / "plans"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs of each plan")
    parser.add_argument(
        "--cohort", action="store_true", help="also the left wrist and the wrist x 0.9, x 1.1"
    )
    args = parser.parse_args()

    from vsurgery.anatomy import load_anatomy
    from vsurgery.plugins.registry import Registry
    from vsurgery.surgery.checks.construct import check_construct
    from vsurgery.surgery.plan import SurgicalPlan

    start = time.perf_counter()
    registry = Registry()
    wrist = load_anatomy("wrist", registry)
    print(f"load the shipped wrist: {time.perf_counter() - start:.1f} s")
    patients = {"wrist": wrist}
    if args.cohort:
        patients |= {
            "wrist-left": load_anatomy("wrist-left", registry),
            "wrist x 0.9": wrist.scaled(0.9),
            "wrist x 1.1": wrist.scaled(1.1),
        }
    for (patient, anatomy), name in itertools.product(patients.items(), ("dorsal", "radial")):
        plan = replace(SurgicalPlan.from_toml(PLANS / f"fca-{name}.toml"), anatomy=anatomy)
        for _ in range(args.repeat):
            start = time.perf_counter()
            pre = plan.start(registry)
            prepared = time.perf_counter() - start
            start = time.perf_counter()
            construct = plan.run(registry, check=False)  # the start again, then the steps
            stepped = time.perf_counter() - start
            start = time.perf_counter()
            table = check_construct(construct, plan.checks)
            checked = time.perf_counter() - start
            print(
                f"{patient:11s} {name:6s} plan: {stepped + checked:5.1f} s in all: cartilage "
                f"and ligaments {prepared:.1f} s, steps {stepped - prepared:.1f} s, checks "
                f"and sweep {checked:.1f} s ({len(pre.cartilage)} cartilage layers, "
                f"{len(construct.implants[0].screws)} screws, {len(table.failures)} hard "
                f"failures, {len(table.warnings)} warnings)"
            )


if __name__ == "__main__":
    main()
