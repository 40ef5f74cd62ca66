"""Compare two solves of one model: the embedded solver's against CalculiX's (issue 12).

Each solve is read from the folder `vsurgery model ... --solve` wrote (`solution.json`,
`evaluation.json`). The quantities compared, each with the tolerance it is judged by:

- the reaction of every boundary set (a vector, N): within 2 %;
- the force of every joint (the resultant over its contact pairs, springs and ligaments,
  a vector, N): within 5 %;
- the implant peaks (von Mises, MPa), raw and filtered, and the peak of each plate and
  screw: within 10 %;
- the load shares (percent): their difference in points, not judged (they follow from
  the reactions and joint forces).

A vector's difference is |a - b| over the larger of |a|, |b| and `FLOOR` times the applied
load: a joint that carries 1 N of a 250 N grip is not judged by how its 1 N differs, but
still counts if it differs by more than 5 % of the floor.

A solver that carries load before any is applied is compared by what the load adds
(`from_rest`): CalculiX 2.20 takes a slave surface that starts inside a curved master as
load, at a clearance of 0 or adjusted alike, and so presses a plate seated in a coarse
bone onto it at rest (docs/calculix-crosscheck.md).
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: The largest relative difference accepted, by quantity.
TOLERANCES = {"reaction": 0.02, "joint force": 0.05, "implant peak": 0.10}
#: Vectors smaller than this share of the applied load are judged against it.
FLOOR = 0.05


@dataclass(frozen=True)
class Difference:
    """One compared quantity: `first` and `second` (magnitudes, in `unit`), their
    `relative` difference (points for a load share), and whether it is `within` its
    tolerance (None: not judged)."""

    quantity: str
    subject: str
    first: float
    second: float
    unit: str
    relative: float
    tolerance: float | None

    @property
    def within(self) -> bool | None:
        return None if self.tolerance is None else self.relative <= self.tolerance


def read_solve(folder: Path) -> dict[str, Any]:
    """Return the solution and evaluation a solve wrote to `folder`."""
    return {
        name: json.loads((folder / f"{name}.json").read_text())
        for name in ("solution", "evaluation")
    }


def compare(first: Mapping[str, Any], second: Mapping[str, Any]) -> list[Difference]:
    """Return the differences between two solves (`read_solve`) of the same model."""
    applied = float(np.linalg.norm(_applied(second)))
    floor = FLOOR * applied
    rows = [
        *_vectors(
            "reaction", first["solution"]["reactions"], second["solution"]["reactions"], floor
        ),
        *_vectors(
            "joint force",
            {k: v["force_N"] for k, v in first["evaluation"]["joint_forces"].items()},
            {k: v["force_N"] for k, v in second["evaluation"]["joint_forces"].items()},
            floor,
        ),
        *_peaks(first["evaluation"].get("implant"), second["evaluation"].get("implant")),
    ]
    for group, shares in second["evaluation"]["load_share"].items():
        for name, share in shares.items():
            other = first["evaluation"]["load_share"][group][name]
            rows.append(
                Difference(
                    "load share", f"{group}: {name}", other, share, "%", abs(other - share), None
                )
            )
    return rows


def from_rest(solve: Mapping[str, Any], rest: Mapping[str, Any]) -> dict[str, Any]:
    """Return `solve` (`read_solve`) less `rest`, the same model solved at a vanishing load
    (`ModelSettings.load_scale` a thousandth of the solve's): the reactions and joint
    forces the load adds to what the solver carries at rest, as a solve `compare` reads.
    The implant's peaks (von Mises stresses, which do not add) and the load shares are
    left out. At a thousandth, the difference leaves 0.1 % of the load's own response
    out, far within the tolerances."""

    def less(now: Mapping[str, Any], before: Mapping[str, Any]) -> dict[str, list[float]]:
        return {
            name: (np.asarray(value, dtype=float) - np.asarray(before[name], dtype=float)).tolist()
            for name, value in now.items()
        }

    joints, rest_joints = solve["evaluation"]["joint_forces"], rest["evaluation"]["joint_forces"]
    forces = less(
        {k: v["force_N"] for k, v in joints.items()},
        {k: v["force_N"] for k, v in rest_joints.items()},
    )
    return {
        "solution": {
            "reactions": less(solve["solution"]["reactions"], rest["solution"]["reactions"])
        },
        "evaluation": {
            "joint_forces": {k: {"force_N": v} for k, v in forces.items()},
            "load_share": {},
        },
    }


def _applied(solve: Mapping[str, Any]) -> np.ndarray:
    """The applied load: minus the sum of the reactions (the solve is in equilibrium)."""
    return -np.sum([np.asarray(r) for r in solve["solution"]["reactions"].values()], axis=0)


def _vectors(
    quantity: str, first: Mapping[str, Any], second: Mapping[str, Any], floor: float
) -> Iterator[Difference]:
    for name in sorted(set(first) | set(second)):
        a = np.asarray(first.get(name, np.zeros(3)), dtype=float)
        b = np.asarray(second.get(name, np.zeros(3)), dtype=float)
        scale = max(float(np.linalg.norm(a)), float(np.linalg.norm(b)), floor, 1e-12)
        yield Difference(
            quantity,
            name,
            float(np.linalg.norm(a)),
            float(np.linalg.norm(b)),
            "N",
            float(np.linalg.norm(a - b)) / scale,
            TOLERANCES[quantity],
        )


def _peaks(
    first: Mapping[str, Any] | None, second: Mapping[str, Any] | None
) -> Iterator[Difference]:
    if first is None or second is None:
        return
    pairs = [
        (f"peak ({kind})", first["peak_von_mises_MPa"][kind], second["peak_von_mises_MPa"][kind])
        for kind in ("raw", "filtered")
    ]
    pairs += [
        (part, value, second["peak_by_part_MPa"][part])
        for part, value in sorted(first["peak_by_part_MPa"].items())
        if part in second["peak_by_part_MPa"]
    ]
    for subject, a, b in pairs:
        yield Difference(
            "implant peak",
            subject,
            a,
            b,
            "MPa",
            abs(a - b) / max(abs(a), abs(b), 1e-12),
            TOLERANCES["implant peak"],
        )


def markdown(case: str, rows: list[Difference], names: tuple[str, str]) -> str:
    """Return the rows as a Markdown table headed by `case`, the two solves named by
    `names` (e.g. ("embedded", "ccx"))."""
    first, second = names
    lines = [
        f"### {case}",
        "",
        f"| quantity | subject | {first} | {second} | difference | tolerance | within |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        unit = "points" if r.quantity == "load share" else "%"
        relative = r.relative if unit == "points" else 100 * r.relative
        tolerance = "-" if r.tolerance is None else f"{100 * r.tolerance:g} %"
        verdict = {None: "-", True: "yes", False: "**no**"}[r.within]
        lines.append(
            f"| {r.quantity} | {r.subject} | {r.first:.4g} {r.unit} | {r.second:.4g} {r.unit} "
            f"| {relative:.2f} {unit} | {tolerance} | {verdict} |"
        )
    return "\n".join(lines) + "\n"
