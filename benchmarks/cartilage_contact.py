"""Two cartilage layers pressed together, solved by the embedded solver and by CalculiX:
the compliance of a joint in contact, which the wrist cross-check found apart
(docs/calculix-crosscheck.md, third run).

    .venv/bin/python benchmarks/cartilage_contact.py [--penalty 10 50 5000] [--mesh 4 3]

Each layer is 4 x 4 x 0.7 mm of quadratic wedges (C3D15, one through the thickness) of
the study's Table 1 neo-Hookean cartilage (C10 = 0.28 MPa, D1 = 0.15 1/MPa): the lower
one held at its base, the upper one (a coarser mesh, so the two do not match) pressed by
1 MPa on its top, which is held across (x, y). Between them frictional penalty contact
(mu 0.02, the given penalty in MPa/mm), touching from the start (a clearance of 0). With
the penalty large the two layers are bonded in effect; with a penalty k the interface adds
about p / k = 1 / k mm of overclosure to the top's displacement where the pressure is
uniform. Prints, per penalty, the top's mean displacement by each solver and the slave
area the embedded solver has in contact.
"""

from __future__ import annotations

import argparse

import numpy as np

from vsurgery.fe.meshes import block_surface, box, stack
from vsurgery.fe.model import (
    Boundary,
    ContactPair,
    ElementBlock,
    FEModel,
    Interaction,
    Material,
    NodeSet,
    Pressure,
    Section,
    Step,
    Surface,
)

THICKNESS_MM = 0.7
SIDE_MM = 4.0
PRESSURE_MPA = 1.0


def layers(lower_cells: int, upper_cells: int, penalty: float) -> FEModel:
    """Return the two layers in contact (see the module)."""
    t = THICKNESS_MM
    nodes, (lower, upper) = stack(
        [
            box((SIDE_MM, SIDE_MM, t), (lower_cells, lower_cells, 1), "C3D15"),
            box((SIDE_MM, SIDE_MM, t), (upper_cells, upper_cells, 1), "C3D15", origin=(0, 0, t)),
        ]
    )
    blocks = (
        ElementBlock("lower", "C3D15", lower),
        ElementBlock("upper", "C3D15", upper, ids=np.arange(len(upper)) + 100_000),
    )

    def surface(name: str, block: str, z: float) -> Surface:
        return block_surface(name, nodes, blocks, block, lambda p: np.isclose(p[:, 2], z))

    return FEModel(
        nodes=nodes,
        blocks=blocks,
        materials=(Material.neo_hookean("cartilage", 0.28, 0.15),),
        sections=(Section("lower", "cartilage"), Section("upper", "cartilage")),
        node_sets=(
            NodeSet("base", np.flatnonzero(np.isclose(nodes[:, 2], 0.0))),
            NodeSet("top", np.flatnonzero(np.isclose(nodes[:, 2], 2 * t))),
        ),
        surfaces=(
            surface("lower-top", "lower", t),
            surface("upper-bottom", "upper", t),
            surface("upper-top", "upper", 2 * t),
        ),
        interactions=(Interaction("joint-behaviour", penalty, 0.02),),
        contacts=(
            ContactPair("joint", "upper-bottom", "lower-top", "joint-behaviour", clearance=0.0),
        ),
        steps=(
            Step(
                nlgeom=True,
                boundaries=(Boundary("base"), Boundary("top", (0, 1))),
                pressures=(Pressure("upper-top", PRESSURE_MPA),),
            ),
        ),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--penalty", type=float, nargs="+", default=[10.0, 50.0, 5000.0])
    parser.add_argument("--mesh", type=int, nargs=2, default=[4, 3], metavar=("LOWER", "UPPER"))
    args = parser.parse_args()

    from vsurgery.solvers import calculix
    from vsurgery.solvers.embedded.solver import solve

    print(
        "| penalty, MPa/mm | embedded: top's displacement, mm | ccx | apart "
        "| embedded: area in contact, mm^2 |"
    )
    print("|---|---|---|---|---|")
    for penalty in args.penalty:
        model = layers(*args.mesh, penalty)
        top = model.node_set("top")
        row = [f"{penalty:g}"]
        try:
            ours = solve(model)
            row.append(f"{-ours.displacement[top, 2].mean():.4f}")
        except Exception as exc:  # a failed solve is a figure too
            ours, row = None, [*row, f"failed: {str(exc)[:60]}"]
        theirs = calculix.solve(model)
        ccx = -theirs.displacement[top, 2].mean()
        row.append(f"{ccx:.4f}")
        if ours is not None:
            row.append(f"{-ours.displacement[top, 2].mean() / ccx - 1:+.1%}")
            row.append(f"{ours.contact['joint'].area:.2f} of {SIDE_MM**2:g}")
        else:
            row += ["-", "-"]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
