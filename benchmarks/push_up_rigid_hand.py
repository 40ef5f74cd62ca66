"""Where the push-up's free hand comes to rest, with the hand as one rigid body.

    .venv/bin/python benchmarks/push_up_rigid_hand.py [--only dorsal] [--held-turning]
        [--moving triquetrum --moving pisiform]

The study's push-up (100 N on the lunate and 100 N on the triquetrum, toward the carpus's
dorsal side after 30 deg of extension; only the proximal radius and ulna held) leaves the
hand to what crosses the radiocarpal joint: the cartilage contact with the radius, the
TFCC springs, the ligaments from the radius and the ulna, and after a scaphoidectomy the
compression springs in the scaphoid's place. The embedded solver does not settle it
(docs/evaluation.md, "The push-up"). This estimate asks why without the finite elements:
everything but the radius and the ulna (bones, cartilage, implant) moves as one rigid body,
and its equilibrium is sought along the load's ramp (in 20 steps, each from the last) as
the minimum of the potential energy:

- each contact pair between the hand and the forearm as a penalty on the hand side's
  contact points (the solver's own, `contact_points`) against the forearm side's faces,
  measured as the solver measures them (`project`: the gap along the normal made
  continuous over the faces, the contact fading out past the rim), with the stiffness
  per area of the pair's penalty in series with its two cartilage layers held between
  bones (k = 1 / (1 / k_n + (t1 + t2) / M), M the cartilage's constrained modulus,
  `layer_modulus`, t the layers' mean thicknesses the model records);
- each spring that crosses from the forearm to the hand on its own curve (ligaments,
  TFCC, scaphoid-space springs), the rigid connectors as stiff springs (the healthy
  wrist's radial collateral ligament);
- the push's nodal forces.

The hand's deformation is left out (the healthy carpus's bones moving against each other
most), so the estimate says where a rigid hand would go, not where the model goes. Each
row: the share of the push, how far the lunate's centre moved (mm; along the push), how
far the hand turned (deg) and about which axis (x radial, y proximal, z dorsal: the
forearm's frame), the forces of what carries most (N; contact and compression springs
negative) and the net force left on the hand (N: the penalty's kinks can stop the
minimisation short). `--held-turning` holds the hand against turning (it may only
translate), as muscles might. `--moving` names the bones that move as one instead (with
their cartilage), everything else held and only the push on them applied: one carpal bone
against its neighbours. About 2 minutes a construct, after the model's build.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from vsurgery.model.build import ModelSettings, build_model
from vsurgery.model.materials import layer_modulus
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.solvers.embedded.contact import MasterSurface, contact_points, project
from vsurgery.surgery.plan import SurgicalPlan

PLANS = Path(__file__).parents[1] / "plugins" / "wrist" / "vsurgery_wrist" / "studies" / "fca"
CONSTRUCTS = {
    "healthy": "wrist",
    "dorsal": str(PLANS / "fca-dorsal.toml"),
    "radial": str(PLANS / "fca-radial.toml"),
}
FOREARM = ("radius", "ulna")
#: The rigid connectors' stiffness here, N/mm: rigid next to everything else.
CONNECTOR_STIFFNESS = 1.0e4
#: The hand is taken to have no equilibrium within reach past these.
MAX_MOVE_MM, MAX_TURN_DEG = 15.0, 60.0
#: An equilibrium is taken as found within this net force on the hand, N.
UNBALANCED_N = 0.5


class RigidHand:
    """The push-up model `built` with everything but the forearm (or only the bones
    `moving`, with their cartilage) one rigid body, turned about the lunate's centre (or
    the moving bones' centroid where the lunate is held); see the module."""

    def __init__(self, built, moving: tuple[str, ...] = ()) -> None:
        model, builder = built.model, built.builder
        bone_of = np.full(model.n_nodes, "", dtype=object)
        for body in builder.bodies.values():
            bone_of[body.nodes] = body.bone
        hand = np.isin(bone_of, moving) if moving else ~np.isin(bone_of, FOREARM)
        x = self.nodes = model.nodes
        lunate = hand & (bone_of == "lunate")
        self.centre = x[lunate if lunate.any() else hand].mean(axis=0)
        modulus = layer_modulus(builder.materials["cartilage"])
        thickness = {}
        for layer in built.records["cartilage"]:
            if "mean_thickness_mm" in layer:
                thickness[layer["joint"]] = thickness.get(layer["joint"], 0.0) + float(
                    layer["mean_thickness_mm"]
                )
        interactions = {i.name: i for i in model.interactions}
        joint_of = {r["pair"]: r["joint"] for r in built.records["joints"] if "pair" in r}
        self.pairs = []
        for pair in model.contacts:
            slave, master = model.surface_faces(pair.slave), model.surface_faces(pair.master)
            on_hand = [hand[np.concatenate([f.ravel() for f in s.values()])].all()
                       for s in (slave, master)]  # fmt: skip
            if on_hand[0] == on_hand[1]:
                continue
            hand_faces, forearm_faces = (slave, master) if on_hand[0] else (master, slave)
            nodes, values, area = contact_points(hand_faces, x)
            triangles = MasterSurface(forearm_faces).triangles
            edges = x[triangles] - x[triangles[:, [1, 2, 0]]]
            layers = thickness.get(joint_of.get(pair.name), 0.0)
            k_n = interactions[pair.interaction].stiffness
            self.pairs.append(
                {
                    "name": pair.name,
                    "points": np.einsum("mk,mki->mi", values, x[nodes]),
                    "area": area,
                    "triangles": triangles,
                    # the search radius, as the solver's: twice the longest edge
                    "radius": 2.0 * float(np.linalg.norm(edges, axis=2).max()),
                    "stiffness": 1.0 / (1.0 / k_n + layers / modulus),  # MPa/mm
                }
            )
        self.springs = []
        for spring in model.springs:
            a, b = spring.nodes[:, 0], spring.nodes[:, 1]
            crossing = hand[a] != hand[b]
            if not crossing.any():
                continue
            a, b = a[crossing], b[crossing]
            on_hand = np.where(hand[a], a, b)
            elongation = np.asarray(spring.elongation, dtype=float)
            force = np.asarray(spring.force, dtype=float)
            work = np.concatenate(
                [[0.0], np.cumsum(0.5 * (force[1:] + force[:-1]) * np.diff(elongation))]
            )
            self.springs.append(
                {
                    "name": spring.name,
                    "forearm": x[np.where(hand[a], b, a)],
                    "hand": x[on_hand],
                    "length": np.linalg.norm(x[a] - x[b], axis=1),
                    "curve": (elongation, force, work),
                }
            )
        self.connectors = []
        for connector in model.connectors:
            a, b = connector.nodes[:, 0], connector.nodes[:, 1]
            crossing = hand[a] != hand[b]
            if crossing.any():
                a, b = a[crossing], b[crossing]
                self.connectors.append((x[np.where(hand[a], b, a)], x[np.where(hand[a], a, b)]))
        self.loads = [
            (x[load.nodes], load.forces) for load in model.steps[0].loads if hand[load.nodes].all()
        ]
        self.push = sum(forces.sum(axis=0) for _, forces in self.loads)

    def moved(self, q: np.ndarray, points: np.ndarray) -> np.ndarray:
        """`points` (k, 3) of the hand after its motion `q` (translation, mm; rotation
        vector, rad, about the lunate's centre)."""
        turn = Rotation.from_rotvec(q[3:]).as_matrix()
        return self.centre + (points - self.centre) @ turn.T + q[:3]

    def energy(self, q: np.ndarray, share: float, forces: dict | None = None):
        """Return (potential energy, N mm; its gradient by `q`) at motion `q` under `share`
        of the push; `forces`, if given, is filled with each pair's and spring set's
        force, N."""
        total = 0.0
        moved, pulls = [], []  # the hand's loaded points and the forces on them, N
        for pair in self.pairs:
            points = self.moved(q, pair["points"])
            # the solver's own geometry: the closest point, the gap along the normal made
            # continuous over the faces, and the contact fading out past the rim
            found, _, gap, normal, reach = project(
                points, self.nodes, pair["triangles"], pair["radius"]
            )
            depth = np.where((found >= 0) & (gap < 0), -gap, 0.0)
            push = pair["stiffness"] * pair["area"] * reach * depth  # N, out along the normal
            total += 0.5 * float(np.sum(push * depth))
            moved.append(points)
            pulls.append(push[:, None] * normal)
            if forces is not None:
                forces[pair["name"]] = -float(push.sum())
        for spring in self.springs:
            points = self.moved(q, spring["hand"])
            span = points - spring["forearm"]
            length = np.linalg.norm(span, axis=1)
            force, work = _on_curve(spring["curve"], length - spring["length"])
            total += float(work.sum())
            moved.append(points)
            pulls.append(-(force / np.maximum(length, 1e-12))[:, None] * span)
            if forces is not None:
                forces[spring["name"]] = float(force.sum())
        for forearm, on_hand in self.connectors:
            points = self.moved(q, on_hand)
            span = points - forearm
            length = np.linalg.norm(span, axis=1)
            stretch = length - np.linalg.norm(on_hand - forearm, axis=1)
            total += 0.5 * CONNECTOR_STIFFNESS * float(np.sum(stretch**2))
            moved.append(points)
            pulls.append(-(CONNECTOR_STIFFNESS * stretch / length)[:, None] * span)
        for points, load in self.loads:
            now = self.moved(q, points)
            total -= share * float(np.sum(load * (now - points)))
            moved.append(now)
            pulls.append(share * load)
        points, pull = np.concatenate(moved), np.concatenate(pulls)
        # d/dt = -(the net force); d/d(rotation vector) = -J^T (the net moment about the
        # turned centre), J the exponential map's left Jacobian
        moment = np.cross(points - self.centre - q[:3], pull).sum(axis=0)
        return total, -np.concatenate([pull.sum(axis=0), _left_jacobian(q[3:]).T @ moment])


def _left_jacobian(w: np.ndarray) -> np.ndarray:
    """The left Jacobian of the rotation vector `w` (3,): the spatial rotation that a change
    dw of it adds is J dw."""
    angle = float(np.linalg.norm(w))
    cross = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if angle < 1e-8:
        return np.eye(3) + 0.5 * cross
    return (
        np.eye(3)
        + (1.0 - np.cos(angle)) / angle**2 * cross
        + (angle - np.sin(angle)) / angle**3 * cross @ cross
    )


def _on_curve(curve, elongation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force (N) and stored work (N mm, from the curve's first point) of springs on the
    piecewise-linear `curve` (elongation, force, work at its points), extended with its end
    segments' slopes as the solver extends it."""
    e, f, w = curve
    k = np.diff(f) / np.diff(e)
    i = np.clip(np.searchsorted(e, elongation) - 1, 0, len(e) - 2)
    d = elongation - e[i]
    return f[i] + k[i] * d, w[i] + f[i] * d + 0.5 * k[i] * d**2


def rest(hand: RigidHand, held_turning: bool, steps: int = 20) -> list[dict]:
    """The hand's equilibrium at each of `steps` shares of the push; rows as the module
    says."""
    free = np.array([True] * 3 + [not held_turning] * 3)
    q = np.zeros(6)
    rows = []
    for share in np.linspace(1.0 / steps, 1.0, steps):

        def energy(v, share=share):
            full = np.zeros(6)
            full[free] = v
            value, gradient = hand.energy(full, share)
            return value, gradient[free]

        found = minimize(energy, q[free], jac=True, method="BFGS", options={"gtol": 1e-2})
        if np.linalg.norm(found.jac[:3]) > UNBALANCED_N:
            # the penalty's kinks stop BFGS's line search: a derivative-free polish
            found = minimize(
                lambda v: energy(v)[0], found.x, method="Powell", options={"xtol": 1e-5}
            )
        q[free] = found.x
        forces: dict[str, float] = {}
        _, gradient = hand.energy(q, share, forces)
        turn = float(np.degrees(np.linalg.norm(q[3:])))
        axis = q[3:] / max(np.linalg.norm(q[3:]), 1e-12)
        carried = sorted(forces.items(), key=lambda item: -abs(item[1]))[:6]
        rows.append(
            {
                "share": round(float(share), 3),
                "moved_mm": round(float(np.linalg.norm(q[:3])), 2),
                "along_push_mm": round(float(q[:3] @ hand.push / np.linalg.norm(hand.push)), 2),
                "turned_deg": round(turn, 1),
                "axis": np.round(axis, 2).tolist(),
                "carried_N": {name: round(value, 1) for name, value in carried},
                "unbalanced_N": round(float(np.linalg.norm(gradient[:3])), 3),
            }
        )
        print(json.dumps(rows[-1]), flush=True)
        if rows[-1]["moved_mm"] > MAX_MOVE_MM or turn > MAX_TURN_DEG:
            print(json.dumps({"share": rows[-1]["share"], "no equilibrium within reach": True}))
            break
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=sorted(CONSTRUCTS), action="append")
    parser.add_argument("--held-turning", action="store_true")
    parser.add_argument("--moving", action="append", metavar="BONE")
    parser.add_argument("--mesh-size", type=float, default=5.0)
    args = parser.parse_args()
    registry = Registry(get_plugin_manager())
    for name in args.only or list(CONSTRUCTS):
        source = CONSTRUCTS[name]
        plan = (
            SurgicalPlan.from_toml(source)
            if source.endswith(".toml")
            else SurgicalPlan(anatomy=source, steps=(), name="healthy")
        )
        settings = ModelSettings(mesh_size=args.mesh_size, implant_mesh_size=1.2, envelope=0.4)
        built = build_model(plan.run(registry), registry, "push-up", settings=settings)
        start = time.perf_counter()
        hand = RigidHand(built, tuple(args.moving or ()))
        print(json.dumps({"construct": name, "push_N": np.round(hand.push, 1).tolist(),
                          "pairs": [p["name"] for p in hand.pairs],
                          "stiffness_MPa_per_mm": [round(p["stiffness"], 2) for p in hand.pairs],
                          "held_turning": args.held_turning,
                          "moving": args.moving or "all but the forearm"}))  # fmt: skip
        rest(hand, args.held_turning)
        print(json.dumps({"construct": name, "seconds": round(time.perf_counter() - start, 1)}))


if __name__ == "__main__":
    main()
