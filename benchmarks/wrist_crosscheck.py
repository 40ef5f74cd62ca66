"""Cross-check the embedded solver against CalculiX on the wrist models: each model built
once, its deck solved by both (`vsurgery model ... --solve embedded|calculix`), the two
compared (`vsurgery.report.crosscheck`) and the tables written to a Markdown file. Run
with the machine otherwise idle and note `uptime`; each solve takes 10 to 60 minutes at
the default coarse resolution.

    .venv/bin/python benchmarks/wrist_crosscheck.py --out DIR [--only dorsal:max-grip]
        [--mesh-size 5] [--implant-mesh-size 1.8] [--table docs/calculix-crosscheck.md]
        [--parameter mc1_force=11.28 ...]

A solve already in DIR (its evaluation.json written) is read, not run again. The load
case's parameters (`--parameter`, as `vsurgery model` takes them) go to both solves: a
tenth of the grip's forces is a model that ccx solves where the whole grip it does not.
Targets (issue 12): reactions within 2 %, joint forces within 5 %, implant peaks within
10 %.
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
SOLVERS = ("embedded", "calculix")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of the solves")
    parser.add_argument("--only", action="append", help="construct:load-case (repeatable)")
    parser.add_argument("--mesh-size", type=float, default=5.0)
    parser.add_argument("--implant-mesh-size", type=float, default=1.8)
    parser.add_argument("--envelope", type=float, default=0.4)
    parser.add_argument("--table", type=Path, help="the Markdown file to write")
    parser.add_argument(
        "--parameter", action="append", default=[], help="KEY=VALUE of the load case"
    )
    args = parser.parse_args()

    from vsurgery.report.crosscheck import compare, markdown, read_solve

    runs = [(c, k) for c in CONSTRUCTS for k in CASES]
    if args.only:
        runs = [tuple(item.split(":", 1)) for item in args.only]
    sections = []
    for construct, case in runs:
        folders = {}
        for solver in SOLVERS:
            folder = args.out / f"{construct}--{case}--{solver}"
            folders[solver] = folder
            if (folder / "evaluation.json").is_file():
                continue
            command = [
                sys.executable, "-m", "vsurgery", "model", CONSTRUCTS[construct],
                "--load-case", case, "--out", str(folder),
                "--mesh-size", str(args.mesh_size),
                "--implant-mesh-size", str(args.implant_mesh_size),
                "--envelope", str(args.envelope), "--solve", solver,
            ]  # fmt: skip
            for parameter in args.parameter:
                command += ["--parameter", parameter]
            start = time.perf_counter()
            done = subprocess.run(command, capture_output=True, text=True)
            seconds = time.perf_counter() - start
            print(f"{construct} {case} {solver}: exit {done.returncode} in {seconds:.0f} s")
            if done.returncode:
                print(done.stderr.strip().splitlines()[-1] if done.stderr else "")
        if not all((f / "evaluation.json").is_file() for f in folders.values()):
            sections.append(f"### {construct}, {case}\n\nnot compared: a solve failed\n")
            continue
        rows = compare(read_solve(folders["embedded"]), read_solve(folders["calculix"]))
        failed = [r for r in rows if r.within is False]
        print(f"{construct} {case}: {len(rows)} quantities, {len(failed)} outside tolerance")
        sections.append(markdown(f"{construct}, {case}", rows, ("embedded", "ccx")))
    if args.table:
        args.table.write_text("\n".join(sections))
        print(f"wrote {args.table}")
    else:
        print("\n".join(sections))


if __name__ == "__main__":
    main()
