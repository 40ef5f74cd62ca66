"""Cross-check the embedded solver against CalculiX on the wrist models: each model built
once, its deck solved by both (`vsurgery model ... --solve embedded|calculix`), the two
compared (`vsurgery.report.crosscheck`) and the tables written to a Markdown file. Run
with the machine otherwise idle and note `uptime`; each solve takes 10 to 60 minutes at
the default coarse resolution.

    .venv/bin/python benchmarks/wrist_crosscheck.py --out DIR [--only dorsal:max-grip]
        [--mesh-size 5] [--implant-mesh-size 1.8] [--table docs/calculix-crosscheck.md]
        [--load-scale 0.1] [--joint-gaps geometric] [--from-rest] [--parameter K=V ...]

A solve already in DIR (its evaluation.json written) is read, not run again. The load
scale, the joints' gaps and the load case's parameters (`--load-scale`, `--joint-gaps`,
`--parameter`, as `vsurgery model` takes them) go to every solve. A tenth of the grip is
a model that ccx solves where the whole grip it does not. `--joint-gaps geometric` leaves
the joints' cartilage at the gaps it is meshed with: closed by a clearance of 0 (the
default), curved non-matching faces are read otherwise by ccx 2.20
(`tests/test_fe_clearance.py`). With `--from-rest`, ccx also solves each model at a
thousandth of that load, and a second table compares the embedded solver with what the
load adds to ccx's state at rest (`vsurgery.report.crosscheck.from_rest`). Targets (issue
12): reactions within 2 %, joint forces within 5 %, implant peaks within 10 %.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).parents[1]
CONSTRUCTS = {
    "healthy": "wrist",
    "dorsal": str(ROOT / "docs" / "plans" / "fca-dorsal.toml"),
    "radial": str(ROOT / "docs" / "plans" / "fca-radial.toml"),
}
CASES = ("max-grip", "push-up")
#: Each solve: the solver and the share of the load it is solved at.
SOLVES = {"embedded": ("embedded", 1.0), "calculix": ("calculix", 1.0)}
#: The solve at rest (`--from-rest`), a thousandth of the load.
AT_REST = {"calculix-at-rest": ("calculix", 1e-3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of the solves")
    parser.add_argument("--only", action="append", help="construct:load-case (repeatable)")
    parser.add_argument("--mesh-size", type=float, default=5.0)
    parser.add_argument("--implant-mesh-size", type=float, default=1.8)
    parser.add_argument("--envelope", type=float, default=0.4)
    parser.add_argument("--table", type=Path, help="the Markdown file to write")
    parser.add_argument("--load-scale", type=float, default=1.0, help="every force times this")
    parser.add_argument("--joint-gaps", choices=("closed", "geometric"), default="closed")
    parser.add_argument(
        "--from-rest", action="store_true", help="also compare with ccx's state at rest"
    )
    parser.add_argument(
        "--parameter", action="append", default=[], help="KEY=VALUE of the load case"
    )
    args = parser.parse_args()

    from vsurgery.report.crosscheck import compare, from_rest, markdown, read_solve

    solves = {**SOLVES, **(AT_REST if args.from_rest else {})}

    runs = [(c, k) for c in CONSTRUCTS for k in CASES]
    if args.only:
        runs = [tuple(item.split(":", 1)) for item in args.only]
    sections = []
    for construct, case in runs:
        folders = {}
        for name, (solver, share) in solves.items():
            folder = args.out / f"{construct}--{case}--{name}"
            folders[name] = folder
            if (folder / "evaluation.json").is_file():
                continue
            command = [
                sys.executable, "-m", "vsurgery", "model", CONSTRUCTS[construct],
                "--load-case", case, "--out", str(folder),
                "--mesh-size", str(args.mesh_size),
                "--implant-mesh-size", str(args.implant_mesh_size),
                "--envelope", str(args.envelope), "--solve", solver,
                "--load-scale", repr(args.load_scale * share),
                "--joint-gaps", args.joint_gaps,
            ]  # fmt: skip
            for parameter in args.parameter:
                command += ["--parameter", parameter]
            start = time.perf_counter()
            done = subprocess.run(command, capture_output=True, text=True)
            seconds = time.perf_counter() - start
            print(f"{construct} {case} {name}: exit {done.returncode} in {seconds:.0f} s")
            if done.returncode:
                print(done.stderr.strip().splitlines()[-1] if done.stderr else "")
        if not all((f / "evaluation.json").is_file() for f in folders.values()):
            sections.append(f"### {construct}, {case}\n\nnot compared: a solve failed\n")
            continue
        read = {name: read_solve(folder) for name, folder in folders.items()}
        tables = {"": read["calculix"]}
        if args.from_rest:
            tables[", ccx from rest"] = from_rest(read["calculix"], read["calculix-at-rest"])
        for title, theirs in tables.items():
            rows = compare(read["embedded"], theirs)
            failed = [r for r in rows if r.within is False]
            print(f"{construct} {case}{title}: {len(rows)} quantities, {len(failed)} outside")
            sections.append(markdown(f"{construct}, {case}{title}", rows, ("embedded", "ccx")))
    if args.table:
        args.table.write_text("\n".join(sections))
        print(f"wrote {args.table}")
    else:
        print("\n".join(sections))


if __name__ == "__main__":
    main()
